//! The verifier: checks a task net's interface, 1-safety, deadlock-freedom, proper
//! termination, termination after an abort, clean outputs, stale aborts and livelocks by
//! exhaustive exploration of the closed model, with shortest counterexamples.
//!
//! The closed model: a transition that waits for an event may fire whenever it is enabled
//! (the environment may send the event then, or never). Two input markings are explored:
//! `rest + Begin` and `rest + Begin + Abort` (the Abort present from the start, so it can be
//! taken at any moment and races every completion). See `docs/petri.md` for which check runs
//! under which input marking.

use std::collections::VecDeque;
use std::fmt::{self, Write as _};
use std::time::Duration;

use serde::Serialize;

use crate::explore::{ExploreOptions, StateSpace, explore};
use crate::marking::Marking;
use crate::net::{Interface, Net, PlaceId, TransitionId};
use crate::reduce::{Goals, ReduceOptions, cycle_support, explore_reduced};

/// The properties the verifier checks.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Property {
    /// Structure: ids, arcs, and the interface discipline (Begin/Abort only consumed,
    /// Ok/Fail/Aborted only produced, none marked at rest).
    Interface,
    /// No reachable marking puts two tokens on a place.
    OneSafe,
    /// No reachable dead marking without an output.
    DeadlockFree,
    /// Every dead marking is the rest marking plus exactly one proper output.
    ProperTermination,
    /// With an Abort pending, a final marking stays reachable from every reachable marking
    /// without waiting for any event.
    TerminatesAfterAbort,
    /// When an output is marked, everything else is back at rest.
    CleanOutput,
    /// No inner block is begun while an Abort meant for an earlier run is still pending.
    NoStaleAbort,
    /// No cycle of transitions that never waits for an event (the player would spin).
    LivelockFree,
}

impl Property {
    /// All properties in report order.
    pub const ALL: [Property; 8] = [
        Property::Interface,
        Property::OneSafe,
        Property::DeadlockFree,
        Property::ProperTermination,
        Property::TerminatesAfterAbort,
        Property::CleanOutput,
        Property::NoStaleAbort,
        Property::LivelockFree,
    ];
    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Property::Interface => "interface",
            Property::OneSafe => "1-safe",
            Property::DeadlockFree => "deadlock-free",
            Property::ProperTermination => "proper termination",
            Property::TerminatesAfterAbort => "terminates after abort",
            Property::CleanOutput => "clean output",
            Property::NoStaleAbort => "no stale abort",
            Property::LivelockFree => "livelock-free",
        }
    }
}

impl fmt::Display for Property {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The input marking of one exploration.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InputMarking {
    /// `rest + Begin`.
    Begin,
    /// `rest + Begin + Abort`.
    BeginAbort,
}

impl InputMarking {
    /// The initial marking for a net with this input.
    pub fn marking(self, net: &Net, iface: &Interface) -> Marking {
        let mut m = Marking::rest(net);
        m.insert(iface.begin);
        if self == InputMarking::BeginAbort {
            m.insert(iface.abort);
        }
        m
    }
}

impl fmt::Display for InputMarking {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            InputMarking::Begin => "rest + Begin",
            InputMarking::BeginAbort => "rest + Begin + Abort",
        })
    }
}

/// A failed property with its shortest counterexample.
#[derive(Clone, Debug, Serialize)]
pub struct Violation {
    /// Which property.
    pub property: Property,
    /// Under which input marking (`None` for structural checks).
    pub input: Option<InputMarking>,
    /// What went wrong, in words.
    pub detail: String,
    /// The firing sequence from the initial marking.
    pub trace: Vec<TransitionId>,
    /// For livelocks: the cycle of transitions repeated forever after `trace`.
    pub cycle: Vec<TransitionId>,
    /// The bad marking reached by `trace`.
    #[serde(skip)]
    pub marking: Marking,
    /// `trace` with the source names of the transitions.
    pub trace_names: Vec<String>,
    /// `cycle` with names.
    pub cycle_names: Vec<String>,
    /// The bad marking with place names.
    pub marking_names: String,
}

/// Statistics of one exploration.
#[derive(Clone, Debug, Serialize)]
pub struct RunStats {
    /// Input marking.
    pub input: InputMarking,
    /// Distinct reachable markings.
    pub states: usize,
    /// Edges of the reachability graph.
    pub edges: u64,
    /// Dead markings (all proper final ones when the net is correct).
    pub dead: usize,
    /// Wall time.
    pub elapsed: Duration,
    /// The state bound was reached: the verdict is inconclusive.
    pub truncated: bool,
    /// Whether the search fired stubborn sets only (partial-order reduction): `states` and
    /// `edges` are then those of the reduced graph.
    pub reduced: bool,
}

/// The verifier's verdict on a net.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Report {
    /// One entry per exploration.
    pub runs: Vec<RunStats>,
    /// Failed properties (the first counterexample of each property per input marking).
    pub violations: Vec<Violation>,
    /// Why the verdict is inconclusive, if it is.
    pub inconclusive: Option<String>,
    /// How the search was made, where the options asked for something it did not do (e.g.
    /// why the partial-order reduction was not used).
    pub notes: Vec<String>,
}

impl Report {
    /// Whether every property holds and the exploration was complete.
    pub fn is_proved(&self) -> bool {
        self.violations.is_empty() && self.inconclusive.is_none()
    }
    /// Whether `p` was found to fail.
    pub fn fails(&self, p: Property) -> bool {
        self.violations.iter().any(|v| v.property == p)
    }
    /// Total states over all runs.
    pub fn states(&self) -> usize {
        self.runs.iter().map(|r| r.states).sum()
    }
    /// The violations as text, one block each.
    pub fn render_violations(&self) -> String {
        let mut s = String::new();
        for v in &self.violations {
            let _ = write!(s, "{v}");
        }
        if let Some(why) = &self.inconclusive {
            let _ = writeln!(s, "inconclusive: {why}");
        }
        s
    }
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.input {
            Some(i) => writeln!(f, "{} fails from {}: {}", self.property, i, self.detail)?,
            None => writeln!(f, "{} fails: {}", self.property, self.detail)?,
        }
        if self.input.is_some() {
            if self.trace_names.is_empty() {
                writeln!(f, "  at the initial marking")?;
            } else {
                writeln!(f, "  counterexample ({} firings):", self.trace_names.len())?;
            }
            for (k, t) in self.trace_names.iter().enumerate() {
                writeln!(f, "    {:>3}. {t}", k + 1)?;
            }
            if !self.cycle_names.is_empty() {
                writeln!(f, "  then forever, without any event:")?;
                for t in &self.cycle_names {
                    writeln!(f, "         {t}")?;
                }
            }
            writeln!(f, "  marking: {}", self.marking_names)?;
        }
        Ok(())
    }
}

/// Options of the verifier.
#[derive(Clone, Debug)]
pub struct VerifyOptions {
    /// State bound per exploration.
    pub max_states: usize,
    /// Explore with partial-order reduction (stubborn sets, see [`crate::reduce`]); every
    /// property is preserved (`docs/petri.md`). Off: the full reachability graph, the second
    /// opinion.
    pub reduction: bool,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        Self {
            max_states: 5_000_000,
            reduction: true,
        }
    }
}

impl VerifyOptions {
    /// The default options with another state bound.
    pub fn bounded(max_states: usize) -> Self {
        Self {
            max_states,
            ..Self::default()
        }
    }
}

fn names(net: &Net, ts: &[TransitionId]) -> Vec<String> {
    ts.iter().map(|&t| net.transition_name(t)).collect()
}

fn structural(net: &Net, iface: &Interface) -> Vec<String> {
    let mut errs = Vec::new();
    if let Err(e) = net.validate() {
        errs.push(e.to_string());
        return errs;
    }
    let places = iface.places();
    if places.iter().any(|p| p.index() >= net.place_count()) {
        errs.push("an interface place is not a place of the net".into());
        return errs;
    }
    for (k, p) in places.iter().enumerate() {
        if places[..k].contains(p) {
            errs.push(format!(
                "interface place {} is used twice",
                net.place_name(*p)
            ));
        }
    }
    for (t, _) in net.transitions() {
        for &p in net.post(t) {
            if p == iface.begin || p == iface.abort {
                errs.push(format!(
                    "transition {} puts a token on the input place {}",
                    net.transition_name(t),
                    net.place_name(p)
                ));
            }
        }
        for &p in net.pre(t) {
            if p == iface.ok || p == iface.fail || p == iface.aborted {
                errs.push(format!(
                    "transition {} takes a token from the output place {}",
                    net.transition_name(t),
                    net.place_name(p)
                ));
            }
        }
    }
    for &p in net.rest_places() {
        if places.contains(&p) {
            errs.push(format!(
                "interface place {} is marked at rest",
                net.place_name(p)
            ));
        }
    }
    errs
}

const ABORT_NOT_OBEYED: &str = "from this marking no proper final marking can be reached without waiting for an event: the Abort is not obeyed";

struct Checker<'a> {
    net: &'a Net,
    iface: Interface,
    rest: Marking,
    /// For every transition: the (Begin, Abort) of each inner block it begins without
    /// taking that Abort (where a pending Abort would be stale).
    begins_posted: Vec<Vec<(PlaceId, PlaceId)>>,
    /// The transitions that do not wait for an event.
    internal: Vec<TransitionId>,
    /// Search with stubborn sets (the options ask for it and no cycle of internal firings
    /// is possible, see [`verify`]).
    reduce: bool,
    report: Report,
}

/// Whether `t` is enabled in `words` and fires without putting a second token on a place.
fn fires_safely(net: &Net, words: &[u64], t: TransitionId) -> bool {
    let has = |p: &PlaceId| words[p.index() / 64] >> (p.index() % 64) & 1 == 1;
    net.pre(t).iter().all(has)
        && net
            .post(t)
            .iter()
            .all(|p| !has(p) || net.pre(t).contains(p))
}

impl<'a> Checker<'a> {
    fn violation(
        &mut self,
        property: Property,
        input: InputMarking,
        ss: &StateSpace,
        s: u32,
        detail: String,
        cycle: Vec<TransitionId>,
    ) {
        self.violation_with_step(property, input, ss, s, None, detail, cycle);
    }

    #[allow(clippy::too_many_arguments)]
    fn violation_with_step(
        &mut self,
        property: Property,
        input: InputMarking,
        ss: &StateSpace,
        s: u32,
        last_step: Option<TransitionId>,
        detail: String,
        cycle: Vec<TransitionId>,
    ) {
        if self
            .report
            .violations
            .iter()
            .any(|v| v.property == property && v.input == Some(input))
        {
            return;
        }
        let mut trace = ss.trace_to(s);
        trace.extend(last_step);
        let marking = ss.marking(s);
        self.report.violations.push(Violation {
            property,
            input: Some(input),
            detail,
            trace_names: names(self.net, &trace),
            cycle_names: names(self.net, &cycle),
            marking_names: marking.display(self.net),
            trace,
            cycle,
            marking,
        });
    }

    /// The marking of `s` without the interface places, compared with rest.
    fn inner_is_rest(&self, ss: &StateSpace, s: u32) -> bool {
        let words = ss.state_words(s);
        let rest = self.rest.words();
        let iface = self.iface.places();
        for (w, &word) in words.iter().enumerate() {
            let mut word = word;
            for p in iface {
                if p.index() / 64 == w {
                    word &= !(1u64 << (p.index() % 64));
                }
            }
            if word != rest.get(w).copied().unwrap_or(0) {
                return false;
            }
        }
        true
    }

    /// The `(t, a)` pairs of the no-stale-abort check: internal `t` begins a block whose
    /// Abort `a` it does not consume.
    fn stale_pairs(&self) -> Vec<(TransitionId, PlaceId, PlaceId)> {
        let mut pairs = Vec::new();
        for &t in &self.internal {
            for &(begin, abort) in &self.begins_posted[t.index()] {
                pairs.push((t, begin, abort));
            }
        }
        pairs
    }

    /// Checks that `t`, firing in `s`, does not begin a block while its Abort from an
    /// earlier run is pending (`(begin, abort)` one of `t`'s `begins_posted`).
    #[allow(clippy::too_many_arguments)]
    fn check_stale(
        &mut self,
        input: InputMarking,
        ss: &StateSpace,
        s: u32,
        t: TransitionId,
        begin: PlaceId,
        abort: PlaceId,
    ) {
        if !ss.has(s, abort) {
            return;
        }
        let detail = format!(
            "{} begins {} while {} is still pending from an earlier run",
            self.net.transition_name(t),
            self.net.place_name(begin),
            self.net.place_name(abort)
        );
        self.violation_with_step(
            Property::NoStaleAbort,
            input,
            ss,
            s,
            Some(t),
            detail,
            Vec::new(),
        );
    }

    /// The visibility classes of the reduced search (docs/petri.md): for the checks of the
    /// outputs (clean output, proper termination's "Aborted without Abort"), every
    /// transition that can change the interface places' marking or whether the inside is
    /// at rest: those touching an interface place, those that can fire at rest (inputs at
    /// rest or in the interface), those that can bring the block back to rest (no output
    /// inside that is not a rest place); for each no-stale-abort pair `(t, a)`, `t` and
    /// the transitions touching `a`.
    fn visible(&self) -> Vec<Vec<TransitionId>> {
        let net = self.net;
        let iface = self.iface.places();
        let mut at_rest = vec![false; net.place_count()];
        for p in net.rest_places().iter().chain(&iface) {
            at_rest[p.index()] = true;
        }
        let outputs = net
            .transitions()
            .map(|(t, _)| t)
            .filter(|&t| {
                let (pre, post) = (net.pre(t), net.post(t));
                pre.iter().chain(post).any(|p| iface.contains(p))
                    || pre.iter().all(|p| at_rest[p.index()])
                    || post.iter().all(|p| at_rest[p.index()])
            })
            .collect();
        let mut classes = vec![outputs];
        for (t, _, a) in self.stale_pairs() {
            let mut class = vec![t];
            class.extend(
                net.transitions()
                    .map(|(u, _)| u)
                    .filter(|&u| net.pre(u).contains(&a) || net.post(u).contains(&a)),
            );
            classes.push(class);
        }
        classes
    }

    fn run(&mut self, input: InputMarking, opts: &VerifyOptions) {
        let init = input.marking(self.net, &self.iface);
        let i = self.iface;
        let explored = if self.reduce {
            let goals = Goals {
                visible: self.visible(),
                quiescent: (input == InputMarking::BeginAbort).then(|| self.internal.clone()),
                enabling: Vec::new(),
            };
            let ro = ReduceOptions {
                max_states: opts.max_states,
                goals,
            };
            explore_reduced(self.net, &init, &ro).map(|r| (r.space, Some(r.quiescent)))
        } else {
            let eo = ExploreOptions {
                max_states: opts.max_states,
                record_internal_edges: true,
                internal_only: false,
            };
            explore(self.net, &init, &eo).map(|ss| (ss, None))
        };
        let (ss, quiescent) = match explored {
            Ok(x) => x,
            Err(e) => {
                self.report.inconclusive = Some(e.to_string());
                return;
            }
        };
        self.report.runs.push(RunStats {
            input,
            states: ss.len(),
            edges: ss.edge_count,
            dead: ss.dead.len(),
            elapsed: ss.elapsed,
            truncated: ss.truncated,
            reduced: self.reduce,
        });
        if ss.truncated {
            self.report.inconclusive = Some(format!(
                "the state bound of {} markings was reached from {input}; raise the bound or rely on the certificate",
                opts.max_states
            ));
        }
        if let Some(u) = ss.unsafe_firing {
            let detail = format!(
                "firing {} would put a second token on {}",
                self.net.transition_name(u.transition),
                self.net.place_name(u.place)
            );
            // The trace ends with the unsafe firing; the marking shown is the one before it.
            self.violation_with_step(
                Property::OneSafe,
                input,
                &ss,
                u.state,
                Some(u.transition),
                detail,
                Vec::new(),
            );
        }
        let abort_allowed = input == InputMarking::BeginAbort;
        let stale = if ss.has_edges() {
            Vec::new()
        } else {
            self.stale_pairs()
        };
        for s in 0..ss.len() as u32 {
            let ok = ss.has(s, i.ok);
            let fail = ss.has(s, i.fail);
            let ab = ss.has(s, i.aborted);
            let outs = ok as u8 + fail as u8 + ab as u8;
            if ab && !abort_allowed {
                self.violation(
                    Property::ProperTermination,
                    input,
                    &ss,
                    s,
                    "Aborted is marked although no Abort was given".into(),
                    Vec::new(),
                );
            }
            if outs > 0 {
                let abort_left = ss.has(s, i.abort);
                let clean = outs == 1
                    && self.inner_is_rest(&ss, s)
                    && !ss.has(s, i.begin)
                    && !(ab && abort_left);
                if !clean {
                    let detail = if outs > 1 {
                        "two outputs are marked at once".to_string()
                    } else if ab && abort_left {
                        "Aborted is marked but the Abort token is still there".to_string()
                    } else {
                        "an output is marked while places inside the block still hold tokens (the block is not back at rest)".to_string()
                    };
                    self.violation(Property::CleanOutput, input, &ss, s, detail, Vec::new());
                }
            }
            // An inner block must not be begun while an Abort meant for an earlier run of it
            // is still pending (Begin and Abort together is fine: that Abort is for this run).
            // The reduced graph keeps no edges: there the internal transitions that fire
            // safely are the edges.
            if !ss.has_edges() {
                for (t, begin, abort) in stale.iter().copied() {
                    if ss.has(s, abort) && fires_safely(self.net, ss.state_words(s), t) {
                        self.check_stale(input, &ss, s, t, begin, abort);
                    }
                }
            }
            for (_, t) in ss.internal_edges(s) {
                for k in 0..self.begins_posted[t.index()].len() {
                    let (begin, abort) = self.begins_posted[t.index()][k];
                    self.check_stale(input, &ss, s, t, begin, abort);
                }
            }
        }
        let mut finals = vec![false; ss.len()];
        for &s in &ss.dead {
            let ok = ss.has(s, i.ok);
            let fail = ss.has(s, i.fail);
            let ab = ss.has(s, i.aborted);
            let abort_left = ss.has(s, i.abort);
            let outs = ok as u8 + fail as u8 + ab as u8;
            let proper = outs == 1
                && self.inner_is_rest(&ss, s)
                && !ss.has(s, i.begin)
                && match input {
                    InputMarking::Begin => !ab && !abort_left,
                    InputMarking::BeginAbort => ab != abort_left,
                };
            if proper {
                finals[s as usize] = true;
            } else if outs == 0 {
                self.violation(
                    Property::DeadlockFree,
                    input,
                    &ss,
                    s,
                    "a dead marking with no output: nothing can fire and the block never ends"
                        .into(),
                    Vec::new(),
                );
            } else {
                let detail = if abort_allowed && !ab && !abort_left {
                    "the block ended with Ok or Fail but consumed the Abort without acknowledging it".to_string()
                } else if abort_allowed && ab && abort_left {
                    "Aborted is marked but the Abort token is still there".to_string()
                } else {
                    "the block ended but the final marking is not the rest marking plus exactly one output".to_string()
                };
                self.violation(
                    Property::ProperTermination,
                    input,
                    &ss,
                    s,
                    detail,
                    Vec::new(),
                );
            }
        }
        match (input, quiescent) {
            // Reduced: no cycle of internal firings exists (see `verify`), so no livelock.
            (InputMarking::Begin, Some(_)) => {}
            (InputMarking::Begin, None) => self.check_livelock(input, &ss),
            // Reduced: without cycles of internal firings, every internal path ends in a
            // marking where no internal transition fires; a final marking is reachable
            // without events from every marking exactly when each such marking is final.
            (InputMarking::BeginAbort, Some(quiescent)) => {
                if let Some(&bad) = quiescent.iter().find(|&&q| !finals[q as usize]) {
                    self.violation(
                        Property::TerminatesAfterAbort,
                        input,
                        &ss,
                        bad,
                        ABORT_NOT_OBEYED.into(),
                        Vec::new(),
                    );
                }
            }
            (InputMarking::BeginAbort, None) => {
                if !ss.truncated {
                    self.check_abort_termination(input, &ss, &finals);
                }
            }
        }
    }

    /// Backward reachability from proper final markings over internal edges.
    fn check_abort_termination(&mut self, input: InputMarking, ss: &StateSpace, finals: &[bool]) {
        let n = ss.len();
        let mut indeg = vec![0u32; n + 1];
        for s in 0..n as u32 {
            for (d, _) in ss.internal_edges(s) {
                indeg[d as usize + 1] += 1;
            }
        }
        for k in 0..n {
            indeg[k + 1] += indeg[k];
        }
        let mut fill = indeg.clone();
        let mut rev = vec![0u32; indeg[n] as usize];
        for s in 0..n as u32 {
            for (d, _) in ss.internal_edges(s) {
                rev[fill[d as usize] as usize] = s;
                fill[d as usize] += 1;
            }
        }
        let mut good = finals.to_vec();
        let mut queue: VecDeque<u32> = (0..n as u32).filter(|&s| finals[s as usize]).collect();
        while let Some(s) = queue.pop_front() {
            for &p in &rev[indeg[s as usize] as usize..indeg[s as usize + 1] as usize] {
                if !good[p as usize] {
                    good[p as usize] = true;
                    queue.push_back(p);
                }
            }
        }
        // Show where the net waits: a bad marking with no internal move left (it can only
        // wait for an event), the nearest one; else the nearest bad marking.
        let stuck =
            (0..n as u32).find(|&s| !good[s as usize] && ss.internal_edges(s).next().is_none());
        if let Some(bad) = stuck.or_else(|| (0..n as u32).find(|&s| !good[s as usize])) {
            self.violation(
                Property::TerminatesAfterAbort,
                input,
                ss,
                bad,
                ABORT_NOT_OBEYED.into(),
                Vec::new(),
            );
        }
    }

    /// A cycle in the subgraph of internal edges (Kahn's algorithm, then a walk).
    fn check_livelock(&mut self, input: InputMarking, ss: &StateSpace) {
        let n = ss.len();
        let mut indeg = vec![0u32; n];
        for s in 0..n as u32 {
            for (d, _) in ss.internal_edges(s) {
                indeg[d as usize] += 1;
            }
        }
        let mut queue: Vec<u32> = (0..n as u32).filter(|&s| indeg[s as usize] == 0).collect();
        let mut removed = vec![false; n];
        while let Some(s) = queue.pop() {
            removed[s as usize] = true;
            for (d, _) in ss.internal_edges(s) {
                indeg[d as usize] -= 1;
                if indeg[d as usize] == 0 {
                    queue.push(d);
                }
            }
        }
        // Every remaining state lies on or leads into a cycle; walk from the one nearest to
        // the initial marking until a state repeats.
        let Some(start) = (0..n as u32).find(|&s| !removed[s as usize]) else {
            return;
        };
        let mut seen = vec![u32::MAX; n];
        let mut path: Vec<(u32, TransitionId)> = Vec::new();
        let mut cur = start;
        while seen[cur as usize] == u32::MAX {
            seen[cur as usize] = path.len() as u32;
            let Some((d, t)) = ss.internal_edges(cur).find(|(d, _)| !removed[*d as usize]) else {
                return;
            };
            path.push((cur, t));
            cur = d;
        }
        let k = seen[cur as usize] as usize;
        let cycle: Vec<TransitionId> = path[k..].iter().map(|&(_, t)| t).collect();
        let on_cycle = path[k].0;
        self.violation(
            Property::LivelockFree,
            input,
            ss,
            on_cycle,
            "a cycle of transitions that never wait for an event: the player would fire them forever".into(),
            cycle,
        );
    }
}

/// Verifies a task net exhaustively under both input markings.
pub fn verify(net: &Net, iface: &Interface, opts: &VerifyOptions) -> Report {
    let errs = structural(net, iface);
    if !errs.is_empty() {
        let mut report = Report::default();
        for e in errs {
            report.violations.push(Violation {
                property: Property::Interface,
                input: None,
                detail: e,
                trace: vec![],
                cycle: vec![],
                marking: Marking::default(),
                trace_names: vec![],
                cycle_names: vec![],
                marking_names: String::new(),
            });
        }
        return report;
    }
    // Blocks whose Abort place is shared with their parent's (fused sequence, if, while)
    // hold the parent's own Abort: it is checked where the parent is begun. The others get
    // their Abort from their parent's glue, and must never be begun with one pending.
    let mut iface_of: std::collections::HashMap<crate::net::OriginId, Interface> =
        std::collections::HashMap::new();
    for (o, sub) in net.interfaces() {
        iface_of.insert(*o, *sub);
    }
    let mut abort_of_begin = vec![None; net.place_count()];
    for (o, sub) in net.interfaces() {
        if sub == iface {
            continue;
        }
        let parent_abort = net
            .origin(*o)
            .parent
            .and_then(|p| iface_of.get(&p))
            .map(|pi| pi.abort);
        if parent_abort != Some(sub.abort) {
            abort_of_begin[sub.begin.index()] = Some(sub.abort);
        }
    }
    let begins_posted = net
        .transitions()
        .map(|(t, _)| {
            net.post(t)
                .iter()
                .filter_map(|&p| abort_of_begin[p.index()].map(|a| (p, a)))
                .filter(|(_, a)| !net.pre(t).contains(a))
                .collect()
        })
        .collect();
    let internal: Vec<TransitionId> = net
        .transitions()
        .filter(|(_, tr)| !tr.trigger.is_event())
        .map(|(t, _)| t)
        .collect();
    let mut report = Report::default();
    // The reduction's argument for livelocks and for termination after an abort needs
    // every firing sequence of internal transitions to be finite (docs/petri.md).
    let reduce = opts.reduction
        && {
            let support = cycle_support(net, &internal);
            if !support.is_empty() {
                report.notes.push(format!(
                "partial-order reduction not used: the internal transitions {} may fire in a cycle without any event (a T-invariant over them exists); every property explored in full",
                names(net, &support).join(", ")
            ));
            }
            support.is_empty()
        };
    let mut c = Checker {
        net,
        iface: *iface,
        rest: Marking::rest(net),
        begins_posted,
        internal,
        reduce,
        report,
    };
    c.run(InputMarking::Begin, opts);
    c.run(InputMarking::BeginAbort, opts);
    c.report
}

/// Whether Ok and Fail can be reached from `rest + Begin` without any event.
pub fn instant_facts(net: &Net, iface: &Interface) -> crate::template::Facts {
    let init = InputMarking::Begin.marking(net, iface);
    let eo = ExploreOptions {
        max_states: 1_000_000,
        record_internal_edges: false,
        internal_only: true,
    };
    match explore(net, &init, &eo) {
        Ok(ss) => crate::template::Facts {
            instant_ok: (0..ss.len() as u32).any(|s| ss.has(s, iface.ok)),
            instant_fail: (0..ss.len() as u32).any(|s| ss.has(s, iface.fail)),
        },
        Err(_) => crate::template::Facts {
            instant_ok: true,
            instant_fail: true,
        },
    }
}

/// Replays a firing sequence from an initial marking with the player's semantics; returns
/// the marking reached or the step that could not fire.
pub fn replay(
    net: &Net,
    initial: &Marking,
    trace: &[TransitionId],
) -> Result<Marking, (usize, crate::marking::FireError)> {
    let mut m = initial.clone();
    for (k, &t) in trace.iter().enumerate() {
        m.fire(net, t).map_err(|e| (k, e))?;
    }
    Ok(m)
}
