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
