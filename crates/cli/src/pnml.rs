//! `rauvi-cli verify NET.pnml`: any 1-safe P/T net in PNML (the Model Checking Contest's form
//! included), explored exhaustively: reachable states and edges, deadlocks with a shortest
//! witness, 1-safeness, dead transitions.

use std::path::Path;

use petri::explore::{ExploreOptions, explore};
use petri::{Net, TransitionId};
use serde_json::json;

use crate::{Exit, Fail};

/// The transitions' names along `trace`.
fn names(net: &Net, ids: &[String], trace: &[TransitionId]) -> Vec<String> {
    trace
        .iter()
        .map(|t| {
            let name = net.transition(*t).name.role.to_string();
            match ids.get(t.index()) {
                Some(id) if *id != name => format!("{name} ({id})"),
                _ => name,
            }
        })
        .collect()
}

/// Reads and explores `path`; exit 0 when the exploration is complete and found the net
/// deadlock-free and 1-safe, 1 otherwise (a deadlock, a second token, or the state bound).
pub fn verify(path: &Path, max_states: usize, json_out: bool) -> Result<Exit, Fail> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot read {}: {e}", path.display()),
        )
    })?;
    let pnml = petri::export::from_pnml(&text)
        .map_err(|e| Fail(Exit::BadInput, format!("{}: {e}", path.display())))?;
    let net = &pnml.net;
    let space = explore(
        net,
        &pnml.initial,
        &ExploreOptions {
            max_states,
            record_internal_edges: true,
            internal_only: false,
        },
    )
    .map_err(|e| Fail(Exit::BadInput, format!("{}: {e}", path.display())))?;
    // The shortest witness: the exploration is breadth-first, so the first dead state found
    // has the shortest trace.
    let deadlock = space
        .dead
        .iter()
        .min_by_key(|&&s| space.trace_to(s).len())
        .map(|&s| names(net, &pnml.transition_ids, &space.trace_to(s)));
    let unsafe_firing = space.unsafe_firing.as_ref().map(|u| {
        let mut trace = names(net, &pnml.transition_ids, &space.trace_to(u.state));
        trace.extend(names(net, &pnml.transition_ids, &[u.transition]));
        let name = net.place(u.place).name.role.to_string();
        let place = match pnml.place_ids.get(u.place.index()) {
            Some(id) if *id != name => format!("{name} ({id})"),
            _ => name,
        };
        (trace, place)
    });
    let mut fired = vec![false; net.transition_count()];
    for s in 0..space.len() as u32 {
        for (_, t) in space.internal_edges(s) {
            fired[t.index()] = true;
        }
    }
    let dead: Vec<String> = (0..net.transition_count())
        .filter(|&t| !fired[t])
        .map(|t| names(net, &pnml.transition_ids, &[TransitionId(t as u32)]).remove(0))
        .collect();
    let complete = !space.truncated && unsafe_firing.is_none();
    let ok = complete && space.dead.is_empty();
    if json_out {
        let v = json!({
            "net": path.display().to_string(),
            "places": net.place_count(),
            "transitions": net.transition_count(),
            "initially_marked": pnml.initial.iter().count(),
            "states": space.len(),
            "edges": space.edge_count,
            "truncated": space.truncated,
            "deadlocks": space.dead.len(),
            "deadlock_witness": deadlock,
            "safe": unsafe_firing.is_none(),
            "unsafe_witness": unsafe_firing.as_ref().map(|(trace, place)| json!({
                "trace": trace,
                "place": place,
            })),
            "dead_transitions": dead,
            "elapsed_ms": space.elapsed.as_secs_f64() * 1e3,
        });
        say!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| Fail(Exit::BadInput, e.to_string()))?
        );
    } else {
        say!(
            "net {}: {} places, {} transitions, {} places marked initially",
            path.display(),
            net.place_count(),
            net.transition_count(),
            pnml.initial.iter().count()
        );
        say!(
            "  reachable: {} states, {} edges in {:.1} ms{}",
            space.len(),
            space.edge_count,
            space.elapsed.as_secs_f64() * 1e3,
            if space.truncated {
                format!(" (stopped at --max-states {max_states}: incomplete)")
            } else if unsafe_firing.is_some() {
                " (stopped at the first second token)".into()
            } else {
                String::new()
            }
        );
        match &deadlock {
            Some(trace) => say!(
                "  deadlocks: {} (shortest: {})",
                space.dead.len(),
                if trace.is_empty() {
                    "the initial marking".to_owned()
                } else {
                    trace.join(", ")
                }
            ),
            None => say!("  deadlocks: none"),
        }
        match &unsafe_firing {
            Some((trace, place)) => say!(
                "  1-safe: no: {} puts a second token on {place}",
                trace.join(", ")
            ),
            None => say!("  1-safe: yes"),
        }
        say!(
            "  dead transitions: {}",
            if dead.is_empty() {
                "none".to_owned()
            } else {
                format!("{} ({})", dead.len(), dead.join(", "))
            }
        );
        say!(
            "{}",
            if ok {
                "DEADLOCK-FREE AND 1-SAFE"
            } else if space.truncated {
                "INCONCLUSIVE"
            } else {
                "FAILED"
            }
        );
    }
    Ok(if ok { Exit::Ok } else { Exit::Failed })
}
