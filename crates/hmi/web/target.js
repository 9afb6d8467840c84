// Target characterisation on the mosaic (Figs. 3–4 of the paper; docs/hmi.md). The mosaic is
// drawn on a canvas with pan (drag) and zoom (wheel, Fit, 1:1). The Box tool takes three
// clicks: two corners of one edge of the target, then a point on the opposite edge; the
// Grasp tool two: the grasp points. Clicks are whole mosaic pixels, as the paper's HMI wrote
// them. "Write the intervention" sends the clicks to POST /api/intervention, which computes
// the box, writes the Fig. 4 XML and instantiates the task; what it answers is shown as is.
// This page's address may say `?zoom=1` (1:1, the mosaic's pixel (0, 0) at the canvas'
// corner) and `&task=ID`.
"use strict";
(() => {
  const canvas = $("mosaic");
  const ctx = canvas.getContext("2d");
  const q = new URLSearchParams(location.search);
  let info = null; // GET /api/mosaic
  let image = null;
  const view = { scale: 1, ox: 0, oy: 0 };
  const marks = { target: [], grasp: [] };
  let tool = "box";
  let drag = null;
  let written = null; // the instantiated mission, once proved

  function setTool(t) {
    tool = t;
    $("tool-box").classList.toggle("on", t === "box");
    $("tool-grasp").classList.toggle("on", t === "grasp");
  }

  function fit() {
    if (!info) return;
    view.scale = Math.min(canvas.width / info.width, canvas.height / info.height);
    view.ox = (canvas.width - info.width * view.scale) / 2;
    view.oy = (canvas.height - info.height * view.scale) / 2;
    draw();
  }

  function oneToOne() {
    view.scale = 1;
    view.ox = 0;
    view.oy = 0;
    draw();
  }

  // The box the clicks draw (the server's rule: corners a, b along one edge, c on the
  // opposite edge), for drawing only: the numbers shown come from the server.
  function corners(t) {
    const [a, b, c] = t;
    const ex = b[0] - a[0], ey = b[1] - a[1];
    const len = Math.hypot(ex, ey);
    if (len === 0) return null;
    const nx = -ey / len, ny = ex / len;
    const d = (c[0] - a[0]) * nx + (c[1] - a[1]) * ny;
    return [a, b, [b[0] + nx * d, b[1] + ny * d], [a[0] + nx * d, a[1] + ny * d]];
  }

  const toScreen = (p) => [view.ox + p[0] * view.scale, view.oy + p[1] * view.scale];

  function draw() {
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = "#223";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    if (!image) return;
    ctx.imageSmoothingEnabled = view.scale < 1;
    // Pixel (0, 0)'s centre is the mosaic's origin: the image starts half a pixel before it.
    ctx.setTransform(view.scale, 0, 0, view.scale, view.ox - view.scale / 2, view.oy - view.scale / 2);
    ctx.drawImage(image, 0, 0);
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.lineWidth = 2;
    ctx.strokeStyle = "#ff3b30";
    ctx.fillStyle = "#ff3b30";
    const pts = marks.target;
    if (pts.length === 3 && corners(pts)) {
      ctx.beginPath();
      corners(pts).map(toScreen).forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
      ctx.closePath();
      ctx.stroke();
    } else if (pts.length === 2) {
      const [a, b] = pts.map(toScreen);
      ctx.beginPath();
      ctx.moveTo(a[0], a[1]);
      ctx.lineTo(b[0], b[1]);
      ctx.stroke();
    }
    for (const p of pts) {
      const [x, y] = toScreen(p);
      ctx.fillRect(x - 2, y - 2, 5, 5);
    }
    ctx.strokeStyle = ctx.fillStyle = "#34c759";
    if (marks.grasp.length === 2) {
      const [a, b] = marks.grasp.map(toScreen);
      ctx.beginPath();
      ctx.moveTo(a[0], a[1]);
      ctx.lineTo(b[0], b[1]);
      ctx.stroke();
    }
    for (const p of marks.grasp) {
      const [x, y] = toScreen(p);
      ctx.beginPath();
      ctx.arc(x, y, 5, 0, 2 * Math.PI);
      ctx.stroke();
    }
  }

  // A pointer position as a whole mosaic pixel.
  function pixel(ev) {
    const r = canvas.getBoundingClientRect();
    const sx = ((ev.clientX - r.left) * canvas.width) / r.width;
    const sy = ((ev.clientY - r.top) * canvas.height) / r.height;
    return [Math.round((sx - view.ox) / view.scale), Math.round((sy - view.oy) / view.scale)];
  }

  function world(p) {
    const g = info.georef;
    const right = p[0] * g.metres_per_pixel, up = -p[1] * g.metres_per_pixel;
    const a = (g.rotation_deg * Math.PI) / 180;
    return [g.origin_north + up * Math.cos(a) - right * Math.sin(a), g.origin_east + up * Math.sin(a) + right * Math.cos(a)];
  }

  const fmt = (p) => "(" + p[0] + ", " + p[1] + ") px = (" + world(p).map((v) => v.toFixed(3)).join(", ") + ") m";

  function readouts(server) {
    const dl = $("readouts");
    dl.replaceChildren();
    const add = (k, v) => fact(dl, k, v);
    if (server) {
      const t = server.target;
      add("centroid", "(" + t.centroid.join(", ") + ") px = (" + server.centroid_m.join(", ") + ") m");
      add("size", t.length + " × " + t.width + " px = " + server.size_m.join(" × ") + " m");
      add("orientation", t.orientation_deg + "° (heading " + server.heading_deg + "°)");
      add("grasp", server.grasp_m.map((p) => "(" + p.join(", ") + ")").join(" – ") + " m, " + server.grasp_length_m + " m apart");
      return;
    }
    marks.target.forEach((p, i) => add(["corner 1", "corner 2", "opposite edge"][i], fmt(p)));
    marks.grasp.forEach((p, i) => add("grasp " + (i + 1), fmt(p)));
    if (marks.grasp.length === 2) {
      const [a, b] = marks.grasp;
      const l = Math.hypot(b[0] - a[0], b[1] - a[1]);
      add("grasp length", l.toFixed(2) + " px = " + (l * info.georef.metres_per_pixel).toFixed(4) + " m");
    }
  }

  function click(p) {
    if (!info || p[0] < 0 || p[1] < 0 || p[0] >= info.width || p[1] >= info.height) return;
    if (tool === "box") {
      if (marks.target.length === 3) marks.target = [];
      marks.target.push(p);
      if (marks.target.length === 3) setTool("grasp");
    } else {
      if (marks.grasp.length === 2) marks.grasp = [];
      marks.grasp.push(p);
    }
    readouts(null);
    draw();
  }

  canvas.addEventListener("pointerdown", (ev) => {
    drag = { x: ev.clientX, y: ev.clientY, ox: view.ox, oy: view.oy, moved: false };
    canvas.setPointerCapture(ev.pointerId);
  });
  canvas.addEventListener("pointermove", (ev) => {
    if (info) $("cursor").textContent = fmt(pixel(ev));
    if (!drag) return;
    const dx = ev.clientX - drag.x, dy = ev.clientY - drag.y;
    if (Math.hypot(dx, dy) > 3) drag.moved = true;
    if (drag.moved) {
      view.ox = drag.ox + dx;
      view.oy = drag.oy + dy;
      draw();
    }
  });
  canvas.addEventListener("pointerup", (ev) => {
    if (drag && !drag.moved) click(pixel(ev));
    drag = null;
  });
  canvas.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    const r = canvas.getBoundingClientRect();
    const sx = ev.clientX - r.left, sy = ev.clientY - r.top;
    const k = Math.exp(-ev.deltaY / 500);
    const scale = Math.min(16, Math.max(0.02, view.scale * k));
    view.ox = sx - ((sx - view.ox) * scale) / view.scale;
    view.oy = sy - ((sy - view.oy) * scale) / view.scale;
    view.scale = scale;
    draw();
  }, { passive: false });

  // What every instantiation shows beside its verdict: the diagnostics (warnings included,
  // as the command line renders them), the net (drawn when opened), the run button.
  let netDot = null;
  function shownResult(r) {
    const v = r.verification;
    written = v.compiled && v.proved && !v.unbound.length ? r.mission.source : null;
    $("target-run").disabled = !written;
    $("target-diagnostics").textContent = v.rendered || "no warnings";
    showProof(v, $("target-proof"));
    netDot = v.dot || null;
    $("target-net-svg").replaceChildren();
    if ($("target-net").open) drawNet();
  }
  async function drawNet() {
    if (netDot && !$("target-net-svg").firstChild) await renderNet(netDot, $("target-net-svg"));
  }

  // An HMI XML the operator brings (a Fig. 4 intervention on the mosaic shown, or a survey
  // request), instantiated as `rauvi-cli instantiate` would.
  async function importXml() {
    const file = $("xml-import").files[0];
    const verdict = $("target-verdict");
    if (!file) return;
    try {
      const xml = await file.text();
      const r = await api("/api/instantiate", {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify({ xml }),
      });
      $("xml").textContent = xml;
      $("instantiated").textContent = r.mission.source;
      $("dot").textContent = r.verification.dot || "";
      shownResult(r);
      const v = r.verification;
      verdict.textContent = v.compiled && v.proved ? file.name + " (" + r.kind + "): mission proved deadlock-free and properly terminating" : file.name + ": the mission does not verify";
      verdict.className = v.compiled && v.proved ? "proved" : "refused";
    } catch (e) {
      verdict.textContent = file.name + ": " + e.message;
      verdict.className = "refused";
    }
  }

  async function characterise() {
    const verdict = $("target-verdict");
    verdict.className = "";
    if (marks.target.length !== 3 || marks.grasp.length !== 2) {
      verdict.textContent = "draw the box (3 clicks) and the two grasp points first";
      verdict.className = "refused";
      return;
    }
    verdict.textContent = "writing…";
    try {
      const r = await api("/api/intervention", {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify({ task: $("tasks").value, target: marks.target, grasp: marks.grasp, decimals: $("decimals").value }),
      });
      $("xml").textContent = r.xml;
      $("instantiated").textContent = r.mission.source;
      $("dot").textContent = r.dot || "";
      readouts(r.readouts);
      const v = r.verification;
      const extra = r.warnings.length ? " — " + r.warnings.join("; ") : "";
      shownResult(r);
      if (v.compiled && v.proved) {
        verdict.textContent = (v.unbound.length ? "mission proved; parameters to bind: " + v.unbound.join(", ") : "mission proved deadlock-free and properly terminating") +
          " (" + v.net[0] + " places)" + extra;
        verdict.className = "proved";
      } else {
        verdict.textContent = "the instantiated mission does not verify" + extra;
        verdict.className = "refused";
        $("instantiated").textContent = v.rendered + "\n" + r.mission.source;
      }
    } catch (e) {
      verdict.textContent = "error: " + e.message;
      verdict.className = "refused";
    }
  }

  async function start() {
    try {
      const t = await api("/api/tasks");
      const sel = $("tasks");
      for (const task of t.tasks) {
        const o = document.createElement("option");
        o.value = task.id;
        o.textContent = task.kind;
        o.title = task.doc;
        sel.append(o);
      }
      const showDoc = () => {
        const task = t.tasks.find((x) => x.id === sel.value);
        $("task-doc").textContent = task ? task.doc : "";
      };
      if (q.get("task")) sel.value = q.get("task");
      sel.addEventListener("change", showDoc);
      showDoc();
    } catch (e) {
      $("task-doc").textContent = "error: " + e.message;
    }
    await loadMosaic();
  }

  // The mosaic the server shows (again after one is built from a log).
  async function loadMosaic() {
    try {
      info = await api("/api/mosaic");
    } catch (e) {
      $("mosaic-status").textContent = e.message;
      return;
    }
    marks.target = [];
    marks.grasp = [];
    const img = new Image();
    img.onload = () => {
      image = img;
      $("mosaic-status").textContent = "mosaic " + info.width + " × " + info.height + " px, " + info.georef.metres_per_pixel + " m per pixel";
      canvas.dataset.ready = "1";
      // How long the mosaic took to show, from the page's start (a figure of docs/hmi.md).
      canvas.dataset.shownMs = String(Math.round(performance.now()));
      if (q.get("zoom") === "1") oneToOne();
      else fit();
    };
    img.onerror = () => ($("mosaic-status").textContent = "the mosaic's image does not load");
    img.src = info.image + "?v=" + Date.now() + (token ? "&token=" + encodeURIComponent(token) : "");
  }

  // A mosaic made elsewhere: its PNG and its georeference, checked by the server.
  async function upload() {
    const png = $("mosaic-png").files[0], georef = $("mosaic-georef").files[0];
    if (!png || !georef) {
      $("mosaic-status").textContent = "choose the mosaic's PNG and its georef.toml";
      return;
    }
    const bytes = new Uint8Array(await png.arrayBuffer());
    let bin = "";
    for (let i = 0; i < bytes.length; i += 0x8000) bin += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
    try {
      await api("/api/mosaic/upload", {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify({ png: btoa(bin), georef: await georef.text() }),
      });
      canvas.dataset.ready = "";
      await loadMosaic();
    } catch (e) {
      $("mosaic-status").textContent = "the upload: " + e.message;
    }
  }

  async function build() {
    const log = $("mosaic-log").value;
    if (!log) return;
    $("mosaic-status").textContent = "building the mosaic of " + log + "…";
    canvas.dataset.ready = "";
    try {
      const r = await api("/api/mosaic/build", {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify({ log }),
      });
      await loadMosaic();
      $("mosaic-status").textContent += " · built from " + r.key_images + " of " + r.images + " images, residual " + r.residual_rms_px.toFixed(2) + " px";
    } catch (e) {
      $("mosaic-status").textContent = "the mosaic: " + e.message;
    }
  }

  $("tool-box").addEventListener("click", () => setTool("box"));
  $("tool-grasp").addEventListener("click", () => setTool("grasp"));
  $("clear").addEventListener("click", () => {
    marks.target = [];
    marks.grasp = [];
    setTool("box");
    readouts(null);
    draw();
  });
  $("zoom-fit").addEventListener("click", fit);
  $("zoom-1").addEventListener("click", oneToOne);
  $("characterise").addEventListener("click", characterise);
  $("mosaic-build").addEventListener("click", build);
  $("mosaic-upload").addEventListener("click", upload);
  $("xml-import").addEventListener("change", importXml);
  $("target-net").addEventListener("toggle", () => $("target-net").open && drawNet());
  // The logs, newest first, when the page opens and whenever the list is opened.
  const logs = async () => {
    const sel = $("mosaic-log");
    const keep = sel.value;
    sel.replaceChildren();
    await options(sel, "/api/logs", "names", $("mosaic-status"));
    if (keep && [...sel.options].some((o) => o.value === keep)) sel.value = keep;
  };
  $("mosaic-log").addEventListener("focus", logs);
  logs();
  // The instantiated intervention goes to the editor and runs in the run panel (the
  // scenario chosen there: the world the mosaic was made in).
  $("target-run").addEventListener("click", () => {
    if (!written) return;
    $("source").value = written;
    $("params").value = "";
    $("run").click();
  });
  draw();
  start();
})();
