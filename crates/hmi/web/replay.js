// Replay of a finished run (docs/hmi.md): a log of the --logs directory (or one uploaded:
// POST /api/logs) is read by the server into one timeline (GET /api/replay?log=NAME), which
// the slider scrubs: the track up to the time (the rest faint), the vehicle, battery and
// lights, the running primitives, the safety monitors, the events up to the time, the marking
// (and the net drawn with it, when the log has the net), the camera's last image. The
// address may name a log to open: `?replay=NAME&t=SECONDS`.
"use strict";
(() => {
  const q = new URLSearchParams(location.search);
  let tl = null; // the timeline
  let name = null;
  let shownImage = -1;
  // The log's net, drawn when "The net, marked at this time" is open; marked as scrubbed.
  const net = markedNet($("replay-net"), $("replay-net-svg"));

  // The last index of `xs` whose `t` is at most `t` (xs sorted by t); -1 when none.
  function upTo(xs, t, key = (x) => x.t) {
    let lo = 0, hi = xs.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (key(xs[mid]) <= t) lo = mid + 1;
      else hi = mid;
    }
    return lo - 1;
  }

  function show(t) {
    if (!tl) return;
    $("replay-time").textContent = t.toFixed(1) + " s of " + tl.duration.toFixed(1) + " s";
    const k = upTo(tl.track, t);
    const e = upTo(tl.estimate, t);
    const past = tl.track.slice(0, k + 1).map((p) => [p.position[0], p.position[1]]);
    const future = tl.track.slice(Math.max(k, 0)).map((p) => [p.position[0], p.position[1]]);
    const here = k >= 0 ? tl.track[k] : null;
    const report = tl.report || {};
    plotTrack($("replay-track"), {
      truth: past,
      future,
      nav: tl.estimate.slice(0, e + 1).map((p) => [p.value[0], p.value[1]]),
      marks: [],
      recovery: null,
      object: null,
      vehicle: here ? [here.position[0], here.position[1], here.position[2], here.yaw] : null,
    });
    const dl = $("replay-facts");
    dl.replaceChildren();
    if (report.outcome) fact(dl, "outcome", "mission " + report.outcome);
    if (here) {
      fact(dl, "position", "N " + here.position[0].toFixed(2) + "  E " + here.position[1].toFixed(2) + "  depth " + here.position[2].toFixed(2) + " m");
      fact(dl, "battery", (100 * here.battery).toFixed(1) + " %" + (here.lights ? " · lights on" : ""));
    }
    const pr = upTo(tl.primitives, t);
    fact(dl, "running", pr >= 0 && tl.primitives[pr].value.length ? tl.primitives[pr].value.join(", ") : "—");
    const l = upTo(tl.lines, t);
    const lines = tl.lines.slice(0, l + 1).map((x) => x.t.toFixed(1).padStart(7) + " s  " + x.value);
    const pre = $("replay-events");
    pre.textContent = lines.join("\n");
    pre.scrollTop = pre.scrollHeight;
    pre.dataset.count = String(lines.length);
    const m = upTo(tl.marking, t);
    $("replay-marking").textContent = m >= 0 ? tl.marking[m].places.join("\n") : "";
    net.mark(m >= 0 ? tl.marking[m].ids : []);
    const w = upTo(tl.monitors, t);
    showMonitors(w >= 0 ? tl.monitors[w].value : null, here ? here.battery : 1, t, $("replay-monitors"));
    const i = upTo(tl.images, t, (x) => x);
    const img = $("replay-image");
    img.hidden = i < 0;
    if (i >= 0 && i !== shownImage) {
      shownImage = i;
      img.src = "/api/replay/image?log=" + encodeURIComponent(name) + "&i=" + i + (token ? "&token=" + encodeURIComponent(token) : "");
    }
    $("scrub").dataset.shown = t.toFixed(1);
  }

  async function open(log, at) {
    const status = $("replay-status");
    status.textContent = "reading " + log + "…";
    try {
      tl = await api("/api/replay?log=" + encodeURIComponent(log));
      name = log;
      shownImage = -1;
      net.show(tl.net || null);
      if (!tl.net) $("replay-net-svg").textContent = "this log has no net (written before logs kept it)";
      const s = $("scrub");
      s.max = String(tl.duration);
      s.value = String(at != null ? Math.min(at, tl.duration) : 0);
      status.textContent = log + ": " + tl.messages + " messages, " + tl.images.length + " images" + (tl.cut ? " — the log ends early: " + tl.cut : "");
      status.dataset.open = log;
      show(Number(s.value));
    } catch (e) {
      status.textContent = "error: " + e.message;
    }
  }

  async function list() {
    try {
      const r = await api("/api/logs");
      const sel = $("logs");
      sel.replaceChildren();
      for (const l of r.logs) {
        const o = document.createElement("option");
        o.value = l.name;
        o.textContent = l.name + " (" + (l.bytes / 1e6).toFixed(1) + " MB)";
        sel.append(o);
      }
    } catch (e) {
      $("replay-status").textContent = "error: " + e.message;
    }
  }

  async function upload() {
    const file = $("upload").files[0];
    if (!file) return;
    $("replay-status").textContent = "uploading " + file.name + "…";
    try {
      const headers = { "Content-Type": "application/octet-stream" };
      const r = await api("/api/logs", { method: "POST", headers, body: file });
      await list();
      $("logs").value = r.name;
      await open(r.name);
    } catch (e) {
      $("replay-status").textContent = "the upload: " + e.message;
    }
  }

  $("scrub").addEventListener("input", () => show(Number($("scrub").value)));
  $("logs-refresh").addEventListener("click", list);
  $("replay-open").addEventListener("click", () => $("logs").value && open($("logs").value));
  $("upload").addEventListener("change", upload);
  list().then(() => {
    if (q.get("replay")) open(q.get("replay"), q.get("t") != null ? Number(q.get("t")) : null);
  });
})();
