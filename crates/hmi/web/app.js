// The HMI page: talks to the JSON API (docs/hmi.md). The access token, when the server
// has one, comes from this page's own address (?token=…) and goes with every request.
"use strict";
const token = new URLSearchParams(location.search).get("token");
const $ = (id) => document.getElementById(id);
// The net of the last verification (DOT), drawn when "The net" is opened.
let verifiedDot = null;
async function drawVerifiedNet() {
  if (verifiedDot && !$("verify-net-svg").firstChild) await renderNet(verifiedDot, $("verify-net-svg"));
}

// The shipped mission last loaded into the editor (its path names a run while unedited).
let loaded = null;

async function api(path, options = {}) {
  const headers = Object.assign({}, options.headers || {});
  if (token) headers["Authorization"] = "Bearer " + token;
  const r = await fetch(path, Object.assign({}, options, { headers }));
  const body = await r.json().catch(() => ({ error: "not JSON (" + r.status + ")" }));
  if (!r.ok) throw new Error(body.error || String(r.status));
  return body;
}

// Adds a term and its value to a <dl>.
function fact(dl, k, v) {
  const dt = document.createElement("dt");
  dt.textContent = k;
  const dd = document.createElement("dd");
  dd.textContent = v;
  dl.append(dt, dd);
}

// The proof beside a verdict, into the <dl> `dl`: how it was earned (the certificate: by
// construction from certified templates, or by exhaustive exploration), its findings, and
// what leaves each loop (the loop report of `rauvi-cli verify`).
function showProof(reply, dl) {
  dl.replaceChildren();
  const c = reply.certificate;
  if (c) {
    const how = c.method.kind === "exhaustive"
      ? "explored exhaustively: " + c.method.states + " states"
      : "by construction: " + c.tasks + " tasks composed by " + c.structures + " structures";
    fact(dl, "certificate", how);
    if (c.templates.length) fact(dl, "templates", c.templates.join(", "));
    for (const f of c.findings) fact(dl, "finding", f.kind.replace(/_/g, " ") + (f.origin != null ? " (structure " + f.origin + ")" : ""));
  }
  const said = (xs) => [...new Set(xs.map((x) => x.task + " " + x.outcome))].join(", ");
  for (const l of reply.loops || []) {
    const ways = [];
    if (l.ends_ok.length) ways.push("leaves ok after " + said(l.ends_ok));
    if (l.ends_fail.length) ways.push("leaves failed after " + said(l.ends_fail));
    if (!ways.length) ways.push("nothing inside leaves it: it runs until its structure aborts it");
    const body = l.runs_body.filter((x) => x.kind);
    if (body.length) ways.push("runs again after " + said(body));
    fact(dl, "loop at " + l.line + ":" + l.column, ways.join("; "));
  }
  dl.dataset.loops = String((reply.loops || []).length);
  dl.dataset.certificate = c ? c.method.kind : "";
}

// The safety monitors (a `monitors` readout of the server: crates/hmi/src/monitors.rs) at
// time `t` with the battery then (0..1), into the <dl> `dl`: each started monitor, what it
// watches beside its live value, and its state.
function showMonitors(readout, battery, t, dl) {
  dl.replaceChildren();
  const watches = readout ? readout.watches : [];
  let tripped = 0;
  for (const w of watches) {
    let what = "";
    if (w.watches === "battery") what = "battery " + (100 * battery).toFixed(1) + " %, true below " + w.level + " %";
    else if (w.watches === "leak") what = readout.leak_at != null ? "leak injected at " + readout.leak_at.toFixed(1) + " s" : "no leak";
    else if (w.watches === "usbl") what = "a USBL fix within " + w.level + " s";
    let state = "watching since " + w.since.toFixed(1) + " s";
    if (w.state === "true") state = "TRUE at " + w.at.toFixed(1) + " s";
    else if (w.state === "failed") state = "failed at " + w.at.toFixed(1) + " s" + (w.reason ? ": " + w.reason : "");
    else if (w.state === "stopped") state = "stopped at " + w.at.toFixed(1) + " s";
    if (w.state === "true") tripped += 1;
    fact(dl, w.call, [what, state].filter(Boolean).join(" · "));
  }
  if (!watches.length) fact(dl, "—", "none started" + (t != null ? " by " + t.toFixed(1) + " s" : ""));
  dl.dataset.watching = String(watches.filter((w) => w.state === "watching").length);
  dl.dataset.tripped = String(tripped);
}

// Appends the list `key` of the API's `path` to a <select>, each as value and text; a failure
// is said in `status`.
async function options(select, path, key, status) {
  try {
    const r = await api(path);
    for (const v of r[key]) {
      const o = document.createElement("option");
      o.value = o.textContent = v;
      select.append(o);
    }
  } catch (e) {
    status.textContent = "error: " + e.message;
  }
}

function show(reply) {
  const v = $("verdict");
  if (!reply.compiled) {
    v.textContent = "does not compile";
    v.className = "refused";
  } else if (reply.proved) {
    v.textContent = reply.unbound.length
      ? "proved; parameters to bind: " + reply.unbound.join(", ")
      : "proved deadlock-free and properly terminating";
    v.className = "proved";
  } else {
    v.textContent = "not proved";
    v.className = "refused";
  }
  const facts = $("facts");
  facts.replaceChildren();
  const add = (k, val) => fact(facts, k, val);
  if (reply.net) add("net", reply.net[0] + " places, " + reply.net[1] + " transitions, " + reply.net[2] + " arcs");
  const prims = Object.entries(reply.primitives).map(([k, n]) => (n > 1 ? k + " ×" + n : k));
  if (prims.length) add("primitives", prims.join(", "));
  $("diagnostics").textContent = reply.rendered || "no warnings";
  showProof(reply, $("proof"));
  verifiedDot = reply.dot || null;
  $("verify-net-svg").replaceChildren();
  if ($("verify-net").open) drawVerifiedNet();
}

// The page's address may name a mission to open and ask for its verification:
// /?mission=missions/object_recovery.mcl&verify=1 (a link to a verification).
async function openMission(path, verify) {
  $("missions").value = path;
  if ((await load()) && verify) await check();
}

async function start() {
  try {
    const s = await api("/api/status");
    $("status").textContent = "rauvi " + s.version + (s.mosaic ? " · mosaic " + s.mosaic : "");
    await options($("missions"), "/api/missions", "missions", $("status"));
    const q = new URLSearchParams(location.search);
    if (q.get("mission")) await openMission(q.get("mission"), q.get("verify") === "1");
  } catch (e) {
    $("status").textContent = "error: " + e.message;
  }
}

// Loads the selected (or named) mission into the editor; false when there is none.
async function load() {
  const path = $("missions").value || new URLSearchParams(location.search).get("mission");
  try {
    const m = await api("/api/mission?path=" + encodeURIComponent(path));
    $("source").value = m.source;
    $("params").value = m.params || "";
    loaded = { path, source: m.source };
    return true;
  } catch (e) {
    $("verdict").textContent = "error: " + e.message;
    $("verdict").className = "refused";
    return false;
  }
}

async function check() {
  $("verdict").textContent = "verifying…";
  $("verdict").className = "";
  try {
    const params = $("params").value.trim();
    show(await api("/api/verify", {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ source: $("source").value, params: params || null, name: $("missions").value }),
    }));
  } catch (e) {
    $("verdict").textContent = "error: " + e.message;
    $("verdict").className = "refused";
  }
}

$("load").addEventListener("click", load);
$("verify-net").addEventListener("toggle", () => $("verify-net").open && drawVerifiedNet());
$("verify").addEventListener("click", check);
start();
