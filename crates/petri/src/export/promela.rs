//! Promela for spin: one process whose loop fires one enabled transition per step
//! (`d_step`, so each marking is one state), asserts 1-safety on every output, and leaves
//! the loop only at a proper final marking. A dead marking that is not final is then an
//! *invalid end state* for spin, which gives an independent deadlock/termination verdict.

use std::fmt::Write as _;

use crate::net::{Interface, Net, PlaceId};
use crate::verify::InputMarking;

/// The net as a Promela model started from `input`.
pub fn to_promela(net: &Net, iface: &Interface, input: InputMarking) -> String {
    let n = net.place_count().max(1);
    let init = input.marking(net, iface);
    let rest = crate::marking::Marking::rest(net);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* rauvi Petri net: {} places, {} transitions; start: {input} */",
        net.place_count(),
        net.transition_count()
    );
    let _ = writeln!(s, "bit m[{n}];");
    // Inner places at rest: rest tokens present, everything else (but the interface) empty.
    let iface_places = iface.places();
    let mut inner = Vec::new();
    for (p, _) in net.places() {
        if iface_places.contains(&p) {
            continue;
        }
        inner.push(format!("m[{}] == {}", p.0, rest.contains(p) as u8));
    }
    let inner = if inner.is_empty() {
        "true".to_string()
    } else {
        inner.join(" && ")
    };
    let _ = writeln!(s, "#define AT_REST ({inner})");
    let b = |p: PlaceId| format!("m[{}]", p.0);
    let nb = |p: PlaceId| format!("!m[{}]", p.0);
    let i = iface;
    let finals = match input {
        InputMarking::Begin => vec![
            format!(
                "({} && {} && {} && {} && {})",
                b(i.ok),
                nb(i.fail),
                nb(i.aborted),
                nb(i.abort),
                nb(i.begin)
            ),
            format!(
                "({} && {} && {} && {} && {})",
                b(i.fail),
                nb(i.ok),
                nb(i.aborted),
                nb(i.abort),
                nb(i.begin)
            ),
        ],
        InputMarking::BeginAbort => vec![
            format!(
                "({} && {} && {} && {} && {})",
                b(i.aborted),
                nb(i.ok),
                nb(i.fail),
                nb(i.abort),
                nb(i.begin)
            ),
            format!(
                "({} && {} && {} && {} && {})",
                b(i.ok),
                b(i.abort),
                nb(i.fail),
                nb(i.aborted),
                nb(i.begin)
            ),
            format!(
                "({} && {} && {} && {} && {})",
                b(i.fail),
                b(i.abort),
                nb(i.ok),
                nb(i.aborted),
                nb(i.begin)
            ),
        ],
    };
    let _ = writeln!(s, "#define FINAL (AT_REST && ({}))", finals.join(" || "));
    s.push_str("\nactive proctype net() {\n  d_step {\n");
    for p in init.iter() {
        let _ = writeln!(s, "    m[{}] = 1;", p.0);
    }
    s.push_str("  }\n  do\n");
    for (t, _) in net.transitions() {
        let pre = net.pre(t);
        let post = net.post(t);
        let guard: Vec<String> = pre.iter().map(|&p| b(p)).collect();
        let _ = write!(s, "  :: d_step {{ ({}) ->", guard.join(" && "));
        for &p in pre {
            let _ = write!(s, " m[{}] = 0;", p.0);
        }
        for &p in post {
            let _ = write!(s, " assert(!m[{0}]); m[{0}] = 1;", p.0);
        }
        let name = net.transition_name(t).replace("*/", "* /");
        let _ = writeln!(s, " }} /* t{}: {name} */", t.0);
    }
    s.push_str("  :: FINAL -> break\n  od\n}\n");
    s
}
