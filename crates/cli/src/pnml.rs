//! `rauvi-cli verify NET.pnml`: any 1-safe P/T net in PNML (the Model Checking Contest's form
//! included), explored exhaustively (with partial-order reduction unless `--no-reduction`):
//! states and edges explored, deadlocks with a shortest witness, 1-safeness, dead
//! transitions.

use std::path::Path;

use petri::explore::{
    CompactSpace, ExploreError, ExploreOptions, StateSpace, UnsafeFiring, explore, explore_compact,
};
use petri::export::pnml::BeyondOne;
use petri::reduce::{Goals, ReduceOptions, explore_reduced};
use petri::{Marking, Net, PlaceId, TransitionId, VerifyOptions};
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

/// What an exploration found, by whichever search ran.
enum Explored {
    /// The bitset explorer or the reduced search (parent pointers kept).
    Bitset(StateSpace),
    /// The compact search (keys by one-token components; traces rebuilt backwards).
    Compact(CompactSpace),
}

impl Explored {
    fn len(&self) -> usize {
        match self {
            Explored::Bitset(s) => s.len(),
            Explored::Compact(s) => s.len(),
        }
    }
    fn edges(&self) -> u64 {
        match self {
            Explored::Bitset(s) => s.edge_count,
            Explored::Compact(s) => s.edge_count,
        }
    }
    fn dead(&self) -> &[u32] {
        match self {
            Explored::Bitset(s) => &s.dead,
            Explored::Compact(s) => &s.dead,
        }
    }
    fn unsafe_firing(&self) -> Option<UnsafeFiring> {
        match self {
            Explored::Bitset(s) => s.unsafe_firing,
            Explored::Compact(s) => s.unsafe_firing,
        }
    }
    fn truncated(&self) -> bool {
        match self {
            Explored::Bitset(s) => s.truncated,
            Explored::Compact(s) => s.truncated,
        }
    }
    fn elapsed(&self) -> std::time::Duration {
        match self {
            Explored::Bitset(s) => s.elapsed,
            Explored::Compact(s) => s.elapsed,
        }
    }
    fn trace_to(&self, s: u32) -> Vec<TransitionId> {
        match self {
            Explored::Bitset(x) => x.trace_to(s),
            Explored::Compact(x) => x.trace_to(s),
        }
    }
    fn depth(&self, s: u32) -> usize {
        match self {
            Explored::Bitset(x) => x.trace_to(s).len(),
            Explored::Compact(x) => x.depth(s),
        }
    }
    /// Bits of the compact search's keys, and its bytes per stored state.
    fn compact(&self) -> Option<(u32, f64)> {
        match self {
            Explored::Bitset(_) => None,
            Explored::Compact(s) => Some((
                s.key_bits(),
                s.memory_bytes() as f64 / s.len().max(1) as f64,
            )),
        }
    }
}

/// Explores the net: the full reachability graph, or with `search.reduction` the reduced
/// one (stubborn sets: every deadlock and the first second token are reached). The full
/// graph is explored by the compact search (keys by one-token components) when the net's
/// markings fit its keys, else by the bitset explorer. Returns the graph and the
/// transitions never enabled: in full, those enabled in no marking found; reduced, those
/// no reduced search reaches enabled, where each further search holds the transitions not
/// yet seen in every stubborn set until one of them is enabled (`Goals::enabling`), so
/// that it reaches one if any can be.
fn explore_pnml(
    net: &Net,
    initial: &Marking,
    search: &VerifyOptions,
) -> Result<(Explored, Vec<TransitionId>), petri::explore::ExploreError> {
    let all = || (0..net.transition_count() as u32).map(TransitionId);
    if !search.reduction {
        let opts = ExploreOptions {
            max_states: search.max_states,
            record_internal_edges: false,
            internal_only: false,
        };
        match explore_compact(net, initial, &opts) {
            Ok(space) => {
                let dead = all().filter(|&t| !space.was_enabled(t)).collect();
                return Ok((Explored::Compact(space), dead));
            }
            Err(ExploreError::TooWide) => {}
            Err(e) => return Err(e),
        }
        let space = explore(
            net,
            initial,
            &ExploreOptions {
                record_internal_edges: true,
                ..opts
            },
        )?;
        // Never enabled: not fired, and (for those only an unsafe firing could have
        // enabled) not enabled in any marking found.
        let mut seen = vec![false; net.transition_count()];
        for s in 0..space.len() as u32 {
            for (_, t) in space.internal_edges(s) {
                seen[t.index()] = true;
            }
        }
        let left: Vec<TransitionId> = all().filter(|t| !seen[t.index()]).collect();
        let dead = left
            .into_iter()
            .filter(|&t| {
                !(0..space.len() as u32).any(|s| net.pre(t).iter().all(|&p| space.has(s, p)))
            })
            .collect();
        return Ok((Explored::Bitset(space), dead));
    }
    let run = |enabling: Vec<TransitionId>| {
        let goals = Goals {
            enabling,
            ..Goals::default()
        };
        explore_reduced(
            net,
            initial,
            &ReduceOptions {
                max_states: search.max_states,
                goals,
            },
        )
    };
    let first = run(Vec::new())?;
    let bitset = |space| Explored::Bitset(space);
    let mut seen = first.seen_enabled.clone();
    let mut space = first.space;
    loop {
        let left: Vec<TransitionId> = all().filter(|t| !seen[t.index()]).collect();
        if left.is_empty() || space.truncated {
            return Ok((bitset(space), left));
        }
        let more = run(left.clone())?;
        let found = left.iter().filter(|t| more.seen_enabled[t.index()]).count();
        for t in &left {
            seen[t.index()] |= more.seen_enabled[t.index()];
        }
        space.truncated |= more.space.truncated;
        space.elapsed += more.space.elapsed;
        if found == 0 {
            return Ok((bitset(space), left));
        }
    }
}

/// Reads and explores `path`; exit 0 when the exploration is complete and found the net
/// deadlock-free and 1-safe, 1 otherwise (a deadlock, a second token, or the state bound).
pub fn verify(path: &Path, search: &VerifyOptions, json_out: bool) -> Result<Exit, Fail> {
    let max_states = search.max_states;
    let text = std::fs::read_to_string(path).map_err(|e| {
        Fail(
            Exit::BadInput,
            format!("cannot read {}: {e}", path.display()),
        )
    })?;
    let pnml = petri::export::from_pnml_any(&text)
        .map_err(|e| Fail(Exit::BadInput, format!("{}: {e}", path.display())))?;
    let net = &pnml.net;
    let place = |p: PlaceId| {
        let name = net.place(p).name.role.to_string();
        match pnml.place_ids.get(p.index()) {
            Some(id) if *id != name => format!("{name} ({id})"),
            _ => name,
        }
    };
    let beyond: Vec<String> = pnml
        .beyond_one
        .iter()
        .map(|b| match *b {
            BeyondOne::Marked { place: p, tokens } => {
                format!("{} holds {tokens} tokens initially", place(p))
            }
            BeyondOne::Takes {
                transition,
                place: p,
                weight,
                ..
            } => format!(
                "{} takes {weight} tokens from {} (never enabled while the net is 1-safe)",
                names(net, &pnml.transition_ids, &[transition]).remove(0),
                place(p)
            ),
            BeyondOne::Puts {
                transition,
                place: p,
                weight,
                ..
            } => format!(
                "{} puts {weight} tokens on {} (any firing of it breaks 1-safety)",
                names(net, &pnml.transition_ids, &[transition]).remove(0),
                place(p)
            ),
        })
        .collect();
    // A marking of more than one token per place is beyond the explorer's bitsets: the net
    // is not 1-safe from the start, and that is the answer.
    if let Some((p, tokens)) = pnml.beyond_one.iter().find_map(|b| match *b {
        BeyondOne::Marked { place: p, tokens } => Some((p, tokens)),
        _ => None,
    }) {
        if json_out {
            let v = json!({
                "net": path.display().to_string(),
                "places": net.place_count(),
                "transitions": net.transition_count(),
                "states": 0,
                "edges": 0,
                "truncated": false,
                "explored": false,
                "deadlocks": null,
                "safe": false,
                "unsafe_witness": { "trace": [], "place": place(p), "tokens": tokens },
                "beyond_one_safe": beyond,
            });
            say!(
                "{}",
                serde_json::to_string_pretty(&v)
                    .map_err(|e| Fail(Exit::BadInput, e.to_string()))?
            );
        } else {
            say!(
                "net {}: {} places, {} transitions",
                path.display(),
                net.place_count(),
                net.transition_count()
            );
            say!(
                "  1-safe: no: the initial marking puts {tokens} tokens on {}; not explored (the explorer reads 1-safe markings only)",
                place(p)
            );
            say!("NOT 1-SAFE");
        }
        return Ok(Exit::Failed);
    }
    // The places of the file marked initially (not those standing for heavy arcs).
    let marked = pnml.initial.iter().count()
        - pnml
            .beyond_one
            .iter()
            .filter(|b| matches!(b, BeyondOne::Puts { .. }))
            .count();
    let (space, never_enabled) = explore_pnml(net, &pnml.initial, search)
        .map_err(|e| Fail(Exit::BadInput, format!("{}: {e}", path.display())))?;
    // The shortest witness: the exploration is breadth-first, so the first dead state found
    // has the shortest trace (of the graph explored: the reduced one when reduced).
    let deadlock = space
        .dead()
        .iter()
        .min_by_key(|&&s| space.depth(s))
        .map(|&s| names(net, &pnml.transition_ids, &space.trace_to(s)));
    let unsafe_firing = space.unsafe_firing().map(|u| {
        let mut trace = names(net, &pnml.transition_ids, &space.trace_to(u.state));
        trace.extend(names(net, &pnml.transition_ids, &[u.transition]));
        (trace, place(u.place))
    });
    let dead: Vec<String> = never_enabled
        .iter()
        .map(|&t| names(net, &pnml.transition_ids, &[t]).remove(0))
        .collect();
    let complete = !space.truncated() && unsafe_firing.is_none();
    let ok = complete && space.dead().is_empty();
    if json_out {
        let v = json!({
            "net": path.display().to_string(),
            "places": net.place_count(),
            "transitions": net.transition_count(),
            "initially_marked": marked,
            "states": space.len(),
            "edges": space.edges(),
            "truncated": space.truncated(),
            "reduced": search.reduction,
            "key_bits": space.compact().map(|c| c.0),
            "bytes_per_state": space.compact().map(|c| c.1),
            "deadlocks": space.dead().len(),
            "deadlock_witness": deadlock,
            "safe": unsafe_firing.is_none(),
            "unsafe_witness": unsafe_firing.as_ref().map(|(trace, place)| json!({
                "trace": trace,
                "place": place,
            })),
            "dead_transitions": dead,
            "beyond_one_safe": beyond,
            "elapsed_ms": space.elapsed().as_secs_f64() * 1e3,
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
            marked
        );
        say!(
            "  {}: {} states, {} edges in {:.1} ms{}{}",
            if search.reduction {
                "explored (partial-order reduced)"
            } else {
                "reachable"
            },
            space.len(),
            space.edges(),
            space.elapsed().as_secs_f64() * 1e3,
            match space.compact() {
                Some((bits, bytes)) => format!(", {bits}-bit keys, {bytes:.1} B/state"),
                None => String::new(),
            },
            if space.truncated() {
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
                space.dead().len(),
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
        for b in &beyond {
            say!("  beyond 1-safe: {b}");
        }
        say!(
            "{}",
            if ok {
                "DEADLOCK-FREE AND 1-SAFE"
            } else if space.truncated() {
                "INCONCLUSIVE"
            } else {
                "FAILED"
            }
        );
    }
    Ok(if ok { Exit::Ok } else { Exit::Failed })
}
