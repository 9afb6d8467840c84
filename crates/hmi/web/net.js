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

// A marked net in `details` (a <details> element) drawn into `container` the first time it
// is open, its marking kept and shown as it changes: `show(dot)` for a new net (null: none),
// `mark(ids)` for a new marking.
function markedNet(details, container) {
  let dot = null, places = null, drawing = false, ids = [];
  async function draw() {
    if (!dot || places || drawing || !details.open) return;
    drawing = true;
    try {
      places = await renderNet(dot, container);
      markNet(places, ids, container);
    } finally {
      drawing = false;
    }
  }
  details.addEventListener("toggle", draw);
  return {
    show(d) {
      dot = d;
      places = null;
      ids = [];
      container.replaceChildren();
      draw();
    },
    mark(m) {
      ids = m || [];
      if (places) markNet(places, ids, container);
    },
  };
}
