//! What a mission ends with: on every path to a terminal marking, the last primitive started
//! among the *tracked* ones (for `verify --require-final`: the vehicle's actions and
//! behaviours) is one of the *allowed* ones (`Surface`, `AbortMission`), or none was started.
//!
//! The property is about paths, not markings, so it is checked on a product: the net with
//! three more places, `last:none`, `last:allowed` and `last:other`, one of them marked. Every
//! transition that enables a tracked task is split into three copies, one per place it may
//! find marked, each moving the token to `last:allowed` or `last:other` by the task. The
//! product's markings are the net's markings with the class of the last tracked start; the
//! explorer's dead markings of the product are the net's terminal markings paired with
//! every class some path reaches them with. A dead marking with `last:other` marked is a
//! violation; its shortest trace, mapped back to the net's transitions, is the
//! counterexample.

use crate::explore::{ExploreError, ExploreOptions, explore};
use crate::marking::Marking;
use crate::net::{LocalName, Net, PlaceId, Task, TransitionId};
use mission::{TaskId, Verb};

/// A path on which the last tracked primitive started is not an allowed one.
#[derive(Clone, Debug, PartialEq)]
pub struct FinalActionViolation {
    /// The last tracked task the path started.
    pub last: TaskId,
    /// The firing sequence from the initial marking (the net's transitions).
    pub trace: Vec<TransitionId>,
    /// The terminal marking it ends in.
    pub marking: Marking,
}

/// What the check found.
#[derive(Clone, Debug, PartialEq)]
pub struct FinalActionReport {
    /// Markings of the product explored.
    pub states: usize,
    /// The terminal markings of the net reached with an allowed last start (or none).
    pub terminal_ok: usize,
    /// The first violation found, if any.
    pub violation: Option<FinalActionViolation>,
    /// The state bound was reached before the exploration ended: no verdict.
    pub truncated: bool,
}

impl FinalActionReport {
    /// Every path ends with an allowed last start, and the exploration was complete.
    pub fn holds(&self) -> bool {
        self.violation.is_none() && !self.truncated
    }
}

/// Checks `net` from `initial`: `tracked` says which tasks count, `allowed` which of them may
/// be the last one started.
pub fn check_final_action(
    net: &Net,
    initial: &Marking,
    tracked: &dyn Fn(&Task) -> bool,
    allowed: &dyn Fn(&Task) -> bool,
    max_states: usize,
) -> Result<FinalActionReport, ExploreError> {
    let mut product = net.clone();
    let origin = net
        .places()
        .next()
        .map(|(_, p)| p.origin)
        .or_else(|| net.transitions().next().map(|(_, t)| t.origin));
    let Some(origin) = origin else {
        return Ok(FinalActionReport {
            states: 0,
            terminal_ok: 0,
            violation: None,
            truncated: false,
        });
    };
    let none = product.add_place(origin, LocalName::new("last:none"));
    let good = product.add_place(origin, LocalName::new("last:allowed"));
    let bad = product.add_place(origin, LocalName::new("last:other"));
    // Which net transition each product transition stands for.
    let mut stands_for: Vec<TransitionId> = net.transitions().map(|(t, _)| t).collect();
    let starts = |t: TransitionId| {
        net.transition(t)
            .action
            .and_then(|a| (a.verb == Verb::Enable && tracked(net.task(a.task))).then_some(a.task))
    };
    for (t, tr) in net.transitions() {
        let Some(task) = starts(t) else { continue };
        let to = if allowed(net.task(task)) { good } else { bad };
        let pre = net.pre(t).to_vec();
        let post = net.post(t).to_vec();
        let with = |v: &[PlaceId], p: PlaceId| {
            let mut v = v.to_vec();
            v.push(p);
            v
        };
        product.replace_arcs(t, &with(&pre, none), &with(&post, to));
        for from in [good, bad] {
            product.add_transition(
                tr.origin,
                tr.name.clone(),
                tr.trigger.clone(),
                tr.action,
                &with(&pre, from),
                &with(&post, to),
            );
            stands_for.push(t);
        }
    }
    let mut init = initial.clone();
    init.insert(none);
    let space = explore(
        &product,
        &init,
        &ExploreOptions {
            max_states,
            record_internal_edges: false,
            internal_only: false,
        },
    )?;
    let mut violation = None;
    let mut terminal_ok = 0;
    for &s in &space.dead {
        if !space.has(s, bad) {
            terminal_ok += 1;
            continue;
        }
        if violation.is_some() {
            continue;
        }
        let trace: Vec<TransitionId> = space
            .trace_to(s)
            .into_iter()
            .map(|t| stands_for[t.index()])
            .collect();
        let Some(last) = trace.iter().rev().find_map(|&t| starts(t)) else {
            continue;
        };
        // The net's own places only (the product's three may add a word).
        let mut marking = Marking::default();
        for p in space
            .marking(s)
            .iter()
            .filter(|p| p.index() < net.place_count())
        {
            marking.insert(p);
        }
        violation = Some(FinalActionViolation {
            last,
            trace,
            marking,
        });
    }
    Ok(FinalActionReport {
        states: space.len(),
        terminal_ok,
        violation,
        truncated: space.truncated,
    })
}
