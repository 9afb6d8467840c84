// The mission's net, drawn from its DOT export (petri::export::to_dot: one cluster per task
// and structure, places `p{index}`) by Graphviz compiled to WebAssembly (vendor/viz-global.js,
// loaded only when a net is first shown), and its marking shown live: marked places red.
"use strict";
let vizReady = null;

// Draws `dot` into `container`; the places' shapes by index.
async function renderNet(dot, container) {
  vizReady = vizReady || Viz.instance();
  const viz = await vizReady;
  const svg = viz.renderSVGElement(dot);
  svg.removeAttribute("width");
  svg.removeAttribute("height");
  container.replaceChildren(svg);
  const places = new Map();
  for (const g of svg.querySelectorAll("g.node")) {
    const title = g.querySelector("title");
    if (title && /^p\d+$/.test(title.textContent)) {
      places.set(Number(title.textContent.slice(1)), g.querySelector("ellipse, polygon"));
    }
  }
  container.dataset.places = String(places.size);
  return places;
}

// Colours the marked places (`ids`) and clears the others.
function markNet(places, ids, container) {
  const marked = new Set(ids);
  for (const [id, shape] of places) {
    if (!shape) continue;
    shape.setAttribute("fill", marked.has(id) ? "#ff3b30" : "none");
  }
  container.dataset.marked = String([...marked].filter((id) => places.has(id)).length);
}
