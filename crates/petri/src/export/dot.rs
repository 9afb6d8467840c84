//! Graphviz DOT: one cluster per task and structure, nested as in the source, labelled with
//! the source label; places are circles (filled when marked at rest), transitions boxes
//! (events and actions in their labels).

use std::fmt::Write as _;

use crate::net::{Net, OriginKind, Trigger};
use mission::Verb;

fn esc(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// The net as a DOT digraph.
pub fn to_dot(net: &Net) -> String {
    let n = net.origins().len();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut roots = Vec::new();
    for (i, o) in net.origins().iter().enumerate() {
        match o.parent {
            Some(p) if p.index() < n => children[p.index()].push(i),
            _ => roots.push(i),
        }
    }
    let mut places_of: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (p, pl) in net.places() {
        places_of[pl.origin.index()].push(p.index());
    }
    let mut trans_of: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (t, tr) in net.transitions() {
        trans_of[tr.origin.index()].push(t.index());
    }
    let rest = crate::marking::Marking::rest(net);
    let mut out = String::from(
        "digraph net {\n  rankdir=TB;\n  node [fontname=\"Helvetica\", fontsize=10];\n",
    );
    // Iterative depth-first walk so that deep missions do not overflow the stack.
    enum Step {
        Open(usize, usize),
        Close(usize),
    }
    let mut stack: Vec<Step> = roots.iter().rev().map(|&r| Step::Open(r, 1)).collect();
    while let Some(step) = stack.pop() {
        match step {
            Step::Close(depth) => {
                let _ = writeln!(out, "{}}}", "  ".repeat(depth));
            }
            Step::Open(o, depth) => {
                let ind = "  ".repeat(depth);
                let origin = &net.origins()[o];
                let style = match origin.kind {
                    OriginKind::Task => "rounded,filled\"; fillcolor=\"#eef5ff",
                    OriginKind::Structure => "dashed",
                };
                let _ = writeln!(
                    out,
                    "{ind}subgraph cluster_{o} {{\n{ind}  label=\"{}\"; style=\"{style}\";",
                    esc(&origin.label)
                );
                for &p in &places_of[o] {
                    let pl = &net.places[p];
                    let fill = if rest.contains(crate::net::PlaceId(p as u32)) {
                        ", style=filled, fillcolor=black, fontcolor=white"
                    } else {
                        ""
                    };
                    let _ = writeln!(
                        out,
                        "{ind}  p{p} [shape=circle, label=\"{}\"{fill}];",
                        esc(&pl.name.to_string())
                    );
                }
                for &t in &trans_of[o] {
                    let tr = &net.transitions[t];
                    let mut label = tr.name.to_string();
                    if let Trigger::Event { event, .. } = &tr.trigger {
                        let _ = write!(label, "\\n? {event}");
                    }
                    if let Some(a) = tr.action {
                        let verb = match a.verb {
                            Verb::Enable => "enable",
                            Verb::Disable => "disable",
                            Verb::Execute => "execute",
                        };
                        let _ = write!(label, "\\n! {verb}");
                    }
                    let _ = writeln!(
                        out,
                        "{ind}  t{t} [shape=box, height=0.2, label=\"{}\"];",
                        esc(&label).replace("\\\\n", "\\n")
                    );
                }
                stack.push(Step::Close(depth));
                for &c in children[o].iter().rev() {
                    stack.push(Step::Open(c, depth + 1));
                }
            }
        }
    }
    for (t, _) in net.transitions() {
        for p in net.pre(t) {
            let _ = writeln!(out, "  p{} -> t{};", p.0, t.0);
        }
        for p in net.post(t) {
            let _ = writeln!(out, "  t{} -> p{};", t.0, p.0);
        }
    }
    out.push_str("}\n");
    out
}
