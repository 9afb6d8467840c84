// The run and its live view (docs/hmi.md): "Run in the simulator" posts the editor's mission
// to POST /api/run; GET /api/run/events (server-sent events) tells what happens: the start,
// samples (truth and estimate, battery, lights, running primitives) at up to 20 Hz, the
// mission's records, the safety monitors when they change, the marking, the end. Pause, resume and abort go through
// POST /api/run/command to the executive's operator link. Messages are numbered; a message
// seen twice (told at connection and live) is dropped. The page computes only what it draws.
"use strict";
(() => {
  const canvas = $("track");
  let run = null; // the start message
  let truth = [], nav = [], last = null, seen = 0;
  const events = [];
  const rate = []; // wall-clock times of the last second's samples
  let drawing = false;
  const net = markedNet($("live-net"), $("live-net-svg"));
  let monitors = null; // the last `monitors` readout
  // {domain, commands} when the server follows a mission that runs elsewhere (`--attach`):
  // it starts nothing, and commands only with the operator's token.
  let attached = null;
  // The mosaic the server shows, drawn under the track (fetched at each run's start).
  let mosaicUnder = null;
  async function fetchMosaic() {
    try {
      const info = await api("/api/mosaic");
      const img = new Image();
      img.onload = () => {
        mosaicUnder = { image: img, georef: info.georef };
        canvas.dataset.mosaic = "1";
        redraw();
      };
      img.src = info.image + "?v=" + Date.now() + (token ? "&token=" + encodeURIComponent(token) : "");
    } catch (e) {
      mosaicUnder = null; // no mosaic: the grid alone
    }
  }

  function status(state, text) {
    const s = $("run-status");
    s.dataset.state = state;
    s.textContent = text;
    const live = state === "running" || state === "paused";
    const commands = !attached || attached.commands;
    $("pause").disabled = !commands || !live || state === "paused";
    $("resume").disabled = !commands || state !== "paused";
    $("abort").disabled = !commands || !live;
    $("run").disabled = live || attached !== null;
  }

  function facts(sample) {
    const dl = $("run-facts");
    dl.replaceChildren();
    if (attached) fact(dl, "attached", "the mission of domain " + attached.domain + (attached.commands ? " · commands with the operator's token" : " · read-only"));
    if (run) fact(dl, "mission", run.mission + " · " + run.scenario + " · ×" + run.speed);
    if (!sample) return;
    fact(dl, "time", sample.t.toFixed(1) + " s");
    fact(dl, "truth", "N " + sample.truth[0].toFixed(2) + "  E " + sample.truth[1].toFixed(2) + "  depth " + sample.truth[2].toFixed(2) + " m");
    if (sample.nav) fact(dl, "estimate", "N " + sample.nav[0].toFixed(2) + "  E " + sample.nav[1].toFixed(2) + "  depth " + sample.nav[2].toFixed(2) + " m");
    fact(dl, "battery", (100 * sample.battery).toFixed(1) + " %" + (sample.lights ? " · lights on" : ""));
    fact(dl, "running", sample.active.length ? sample.active.join(", ") : "—");
    showMonitors(monitors, sample.battery, sample.t, $("monitors"));
    const lag = Date.now() - sample.sent_ms;
    fact(dl, "lag", lag + " ms");
    fact(dl, "updates", rate.length + " per second");
    canvas.dataset.lag = String(lag);
    canvas.dataset.rate = String(rate.length);
  }

  function draw() {
    drawing = false;
    plotTrack(canvas, {
      background: mosaicUnder,
      truth,
      nav,
      marks: run ? [run.start, run.recovery] : [],
      recovery: run ? run.recovery : null,
      object: run && run.object ? (last && last.object) || run.object.position : null,
      vehicle: last ? last.truth : null,
    });
  }

  function redraw() {
    if (!drawing) {
      drawing = true;
      requestAnimationFrame(draw);
    }
  }

  function moved() {
    if (!truth.length) return 0;
    const [n0, e0] = truth[0];
    return Math.max(...truth.map(([n, e]) => Math.hypot(n - n0, e - e0)));
  }

  const handlers = {
    start(m) {
      run = m;
      net.show(m.dot || null);
      fetchMosaic();
      truth = []; nav = []; last = null; monitors = null;
      showMonitors(null, 0, null, $("monitors"));
      events.length = 0;
      $("events").textContent = "";
      $("marking").textContent = "";
      status("running", "running " + m.mission);
      facts(null);
      redraw();
    },
    sample(m) {
      last = m;
      truth.push([m.truth[0], m.truth[1]]);
      if (m.nav) nav.push([m.nav[0], m.nav[1]]);
      const now = performance.now();
      rate.push(now);
      while (rate.length && rate[0] < now - 1000) rate.shift();
      if ($("run-status").dataset.state === "running" || $("run-status").dataset.state === "paused") {
        status(m.paused ? "paused" : "running", (m.paused ? "paused at " : "running, ") + m.t.toFixed(1) + " s");
      }
      canvas.dataset.points = String(truth.length);
      canvas.dataset.moved = moved().toFixed(2);
      facts(m);
      redraw();
    },
    record(m) {
      events.push(m.t.toFixed(1).padStart(7) + " s  " + m.line);
      if (events.length > 1000) events.shift();
      const pre = $("events");
      pre.textContent = events.join("\n");
      pre.scrollTop = pre.scrollHeight;
    },
    monitors(m) {
      monitors = m;
      showMonitors(m, last ? last.battery : 1, m.t, $("monitors"));
    },
    marking(m) {
      net.mark(m.ids);
      $("marking").textContent = m.places.length + " marked at " + m.t.toFixed(1) + " s:\n" + m.places.join("\n");
    },
    end(m) {
      status("ended", "mission " + m.outcome + " after " + m.duration.toFixed(1) + " s");
      const dl = $("run-facts");
      fact(dl, "distance", m.distance.toFixed(1) + " m");
      fact(dl, "log", m.log + (m.log_messages != null ? " (" + m.log_messages + " messages)" : ""));
    },
    error(m) {
      status("failed", "the run failed: " + m.error);
    },
  };

  // The stream is opened once there is a run (started here or by another page: the page
  // asks every 3 s until then), not before: an idle page holds no connection open.
  let source = null;
  function listen() {
    if (source) return;
    source = new EventSource("/api/run/events" + (token ? "?token=" + encodeURIComponent(token) : ""));
    for (const [name, handle] of Object.entries(handlers)) {
      source.addEventListener(name, (ev) => {
        const m = JSON.parse(ev.data);
        if (m.n <= seen) return;
        seen = m.n;
        handle(m);
      });
    }
  }

  async function start() {
    const speed = Number($("speed").value);
    status("running", "starting…");
    try {
      const params = $("params").value.trim();
      await api("/api/run", {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify({
          source: $("source").value,
          params: params || null,
          scenario: $("scenarios").value || null,
          speed,
          name: loaded && loaded.source === $("source").value ? loaded.path : "edited mission",
        }),
      });
      listen();
    } catch (e) {
      status("failed", "not started: " + e.message);
    }
  }

  async function command(c) {
    try {
      await api("/api/run/command", {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify({ command: c }),
      });
      $("run-status").textContent += " · " + c + " sent";
    } catch (e) {
      $("run-status").textContent += " · " + c + ": " + e.message;
    }
  }

  async function init() {
    await options($("scenarios"), "/api/scenarios", "scenarios", $("run-status"));
    const look = async () => {
      if (source) return;
      try {
        const r = await api("/api/run");
        if (r.attached && !attached) {
          attached = r.attached;
          status(r.state === "idle" ? "idle" : r.state, "attached to the mission of domain " + attached.domain + (attached.commands ? "" : " (read-only)"));
          facts(null);
        }
        if (r.state !== "idle" || attached) listen();
      } catch (e) {
        // the next look tells
      }
    };
    await look();
    const timer = setInterval(() => (source ? clearInterval(timer) : look()), 3000);
  }

  $("run").addEventListener("click", start);
  $("pause").addEventListener("click", () => command("pause"));
  $("resume").addEventListener("click", () => command("resume"));
  $("abort").addEventListener("click", () => command("abort"));
  status("idle", "no run yet");
  init();
})();
