//! The Petri-net player (the Mission Control System's core): runs a net with exactly the
//! verifier's firing rule, event-driven and deterministic.
//!
//! - After each input it fires enabled internal transitions until none is left
//!   (quiescence), always the lowest-numbered enabled one first, so the same inputs give the
//!   same firings and actions.
//! - An event fires the enabled transition waiting for it; an event that no enabled
//!   transition waits for is recorded and dropped (counted), never turned into a token.
//! - Enabling is incremental: a firing re-examines only the transitions that read the places
//!   it changed (a count of marked input places per transition).
//! - Timers of the executive (tasks built from the `timer` template) run on the time the
//!   caller passes in: simulated time under the simulator, monotonic time on a vehicle.
//! - Every input, firing and action goes to a trace with its timestamp; replaying the
//!   recorded inputs reproduces the same trace.

use std::borrow::Cow;
use std::cmp::Reverse;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap, HashMap};

use serde::Serialize;

use crate::certificate::CertifiedNet;
use crate::marking::Marking;
use crate::net::{Interface, Net, PlaceId, TransitionId, Trigger};
use mission::{Action, Arg, Command, Input, Nanos, TaskId};

/// How the mission ended.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The root block ended ok.
    Ok,
    /// The root block ended with a failure.
    Fail,
    /// The root block took the operator's abort.
    Aborted,
}

/// One line of the trace.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "what", rename_all = "snake_case")]
pub enum TraceEntry {
    /// An input arrived.
    Input {
        /// When.
        at: Nanos,
        /// What.
        input: Input,
    },
    /// An executive timer expired.
    TimerExpired {
        /// When.
        at: Nanos,
        /// The timer task.
        task: TaskId,
    },
    /// A transition fired (the marking change is its pre- and postset).
    Fired {
        /// When.
        at: Nanos,
        /// Which.
        transition: TransitionId,
    },
    /// The operator's Abort was accepted: a token on the root's Abort place (the one marking
    /// change that is not a firing, besides the Begin token of `start`).
    Aborted {
        /// When.
        at: Nanos,
    },
    /// An action was dispatched.
    Action {
        /// When.
        at: Nanos,
        /// Which.
        action: Action,
    },
    /// An event no transition of the net takes, in any marking: a misspelt event, a task
    /// id that is not in the mission, an architecture that does not match the catalog. It
    /// changes nothing; it is recorded so that it is reported, never silently lost.
    Unexpected {
        /// When.
        at: Nanos,
        /// What.
        input: Input,
    },
    /// An input no enabled transition was waiting for; dropped.
    Dropped {
        /// When.
        at: Nanos,
        /// What.
        input: Input,
    },
}

/// Counters.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct PlayerStats {
    /// Transitions fired.
    pub firings: u64,
    /// Actions dispatched.
    pub actions: u64,
    /// Inputs dropped because nothing waited for them now (stale events, an Abort after
    /// the end).
    pub dropped: u64,
    /// Events that no transition of the net takes at all (see [`TraceEntry::Unexpected`]).
    pub unexpected: u64,
}

/// Why the player could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PlayerError {
    /// The net is malformed.
    #[error("the net is malformed: {0}")]
    Net(#[from] crate::net::NetError),
    /// A timer task has no duration argument in seconds.
    #[error("timer task {0} needs a duration in seconds as its first argument, got {1}")]
    TimerArgument(u32, String),
    /// The net's certificate has findings.
    #[error(
        "the net is not proved ({0} finding(s) in its certificate): only proved nets are played"
    )]
    NotProved(usize),
    /// A firing would break 1-safety: the net was not verified.
    #[error("firing {0} would put a second token on {1}: the net is not 1-safe")]
    Unsafe(String, String),
}

/// Runs one net.
///
/// Deterministic: the same inputs give the same actions and the same trace.
///
/// ```
/// use mission::{Input, TaskOutcome, Verb};
/// use petri::player::{Outcome, Player};
/// use petri::{NetBuilder, PrimitiveKind, Source};
///
/// let action = PrimitiveKind::Action.certified().expect("a built-in template");
/// let mut b = NetBuilder::new();
/// let goto = b.task(action, "Goto", vec![], Source::label("Goto"));
/// let surface = b.task(action, "Surface", vec![], Source::label("Surface"));
/// let root = b.sequence(Source::label("mission"), vec![goto, surface])?;
/// let net = b.finish(root)?;
///
/// let mut player = Player::new(&net)?;
/// let first = player.start(0)?; // enable Goto
/// assert_eq!(first.len(), 1);
/// assert_eq!(first[0].verb, Verb::Enable);
/// // Goto ends ok: its disable, and Surface's enable.
/// let next = player.input(1, Input::outcome(first[0].task, TaskOutcome::Ok))?;
/// let surface = next.iter().find(|a| a.verb == Verb::Enable).expect("Surface begins");
/// player.input(2, Input::outcome(surface.task, TaskOutcome::Ok))?;
/// assert_eq!(player.finished(), Some(Outcome::Ok));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Player<'n> {
    net: &'n Net,
    root: Interface,
    marking: Marking,
    marked_inputs: Vec<u32>,
    pre_len: Vec<u32>,
    consumers_off: Vec<u32>,
    consumers: Vec<u32>,
    /// Enabled internal transitions, lowest id first (entries are checked when popped).
    ready: BinaryHeap<Reverse<u32>>,
    in_ready: Vec<bool>,
    /// For each event transition, its slot: one per distinct (task, event).
    slot_of: Vec<u32>,
    slots: HashMap<(TaskId, Cow<'static, str>), u32>,
    /// Enabled transitions waiting for each slot's event.
    waiting: Vec<Vec<u32>>,
    timers: BTreeMap<(Nanos, TaskId), ()>,
    timer_task: Vec<Option<Nanos>>,
    started: bool,
    paused: bool,
    queued: std::collections::VecDeque<(Nanos, Input)>,
    trace: Vec<TraceEntry>,
    actions: Vec<Action>,
    stats: PlayerStats,
    record_trace: bool,
}

impl<'n> Player<'n> {
    /// A player for a certified, proved net, at the rest marking (not started). A net whose
    /// certificate has findings is refused: only proved missions run.
    pub fn new(certified: &'n CertifiedNet) -> Result<Self, PlayerError> {
        if !certified.is_proved() {
            return Err(PlayerError::NotProved(
                certified.certificate().findings().len(),
            ));
        }
        let (net, root) = (certified.net(), certified.interface());
        net.validate()?;
        let np = net.place_count();
        let nt = net.transition_count();
        let (consumers_off, consumers) = crate::net::by_place(np, || {
            net.transitions()
                .flat_map(|(t, _)| net.pre(t).iter().map(move |p| (p.index(), t.0)))
        });
        let mut slots: HashMap<(TaskId, Cow<'static, str>), u32> = HashMap::new();
        let mut slot_of = vec![u32::MAX; nt];
        for (t, tr) in net.transitions() {
            if let Trigger::Event { task, event } = &tr.trigger {
                let n = slots.len() as u32;
                slot_of[t.index()] = *slots.entry((*task, event.clone())).or_insert(n);
            }
        }
        let waiting = vec![Vec::new(); slots.len()];
        let mut timer_task = vec![None; net.tasks().len()];
        for (k, task) in net.tasks().iter().enumerate() {
            if &*task.template == "timer" {
                let secs = match task.args.first() {
                    Some(Arg::Number(s)) if s.is_finite() && *s >= 0.0 => *s,
                    other => {
                        return Err(PlayerError::TimerArgument(k as u32, format!("{other:?}")));
                    }
                };
                timer_task[k] = Some((secs * 1e9).round() as Nanos);
            }
        }
        let mut p = Player {
            net,
            root,
            marking: Marking::empty(np),
            marked_inputs: vec![0; nt],
            pre_len: net
                .transitions()
                .map(|(t, _)| net.pre(t).len() as u32)
                .collect(),
            consumers_off,
            consumers,
            ready: BinaryHeap::new(),
            in_ready: vec![false; nt],
            slot_of,
            slots,
            waiting,
            timers: BTreeMap::new(),
            timer_task,
            started: false,
            paused: false,
            queued: std::collections::VecDeque::new(),
            trace: Vec::new(),
            actions: Vec::new(),
            stats: PlayerStats::default(),
            record_trace: true,
        };
        for &pl in net.rest_places() {
            p.add_token(pl)?;
        }
        Ok(p)
    }

    /// Turns the trace off (benchmarks); counters are kept.
    pub fn without_trace(mut self) -> Self {
        self.record_trace = false;
        self
    }

    fn log(&mut self, e: TraceEntry) {
        if self.record_trace {
            self.trace.push(e);
        }
    }

    fn add_token(&mut self, p: PlaceId) -> Result<(), PlayerError> {
        if !self.marking.insert(p) {
            return Err(PlayerError::Unsafe(
                String::from("(input)"),
                self.net.place_name(p),
            ));
        }
        let (a, b) = (
            self.consumers_off[p.index()] as usize,
            self.consumers_off[p.index() + 1] as usize,
        );
        for k in a..b {
            let t = self.consumers[k] as usize;
            self.marked_inputs[t] += 1;
            if self.marked_inputs[t] == self.pre_len[t] {
                self.enable(t as u32);
            }
        }
        Ok(())
    }

    fn remove_token(&mut self, p: PlaceId) {
        self.marking.remove(p);
        let (a, b) = (
            self.consumers_off[p.index()] as usize,
            self.consumers_off[p.index() + 1] as usize,
        );
        for k in a..b {
            let t = self.consumers[k] as usize;
            if self.marked_inputs[t] == self.pre_len[t] {
                self.disable(t as u32);
            }
            self.marked_inputs[t] -= 1;
        }
    }

    fn enable(&mut self, t: u32) {
        let slot = self.slot_of[t as usize];
        if slot == u32::MAX {
            if !self.in_ready[t as usize] {
                self.in_ready[t as usize] = true;
                self.ready.push(Reverse(t));
            }
        } else {
            self.waiting[slot as usize].push(t);
        }
    }

    fn disable(&mut self, t: u32) {
        // Internal transitions stay in the heap and are skipped when popped if no longer
        // enabled; event transitions leave their slot now.
        let slot = self.slot_of[t as usize];
        if slot != u32::MAX {
            self.waiting[slot as usize].retain(|&x| x != t);
        }
    }

    fn is_enabled(&self, t: u32) -> bool {
        self.marked_inputs[t as usize] == self.pre_len[t as usize]
    }

    fn fire(&mut self, now: Nanos, t: TransitionId) -> Result<(), PlayerError> {
        let net = self.net;
        // A place both read and written (a read arc, like `stopping` in the parallels) keeps
        // its token: leaving it untouched gives the same marking without re-examining all
        // the transitions that read it.
        let (pre, post) = (net.pre(t), net.post(t));
        for &p in pre {
            if !post.contains(&p) {
                self.remove_token(p);
            }
        }
        for &p in post {
            if pre.contains(&p) {
                continue;
            }
            if self.marking.contains(p) {
                return Err(PlayerError::Unsafe(
                    net.transition_name(t),
                    net.place_name(p),
                ));
            }
            self.add_token(p)?;
        }
        self.stats.firings += 1;
        self.log(TraceEntry::Fired {
            at: now,
            transition: t,
        });
        if let Some(a) = net.transition(t).action {
            self.stats.actions += 1;
            self.actions.push(a);
            self.log(TraceEntry::Action { at: now, action: a });
            if let Some(d) = self.timer_task.get(a.task.index()).copied().flatten() {
                match a.verb {
                    mission::Verb::Enable => {
                        self.timers.insert((now.saturating_add(d), a.task), ());
                    }
                    _ => self.timers.retain(|&(_, task), _| task != a.task),
                }
            }
        }
        Ok(())
    }

    /// Fires internal transitions until none is enabled (lowest id first).
    fn settle(&mut self, now: Nanos) -> Result<(), PlayerError> {
        while !self.paused {
            let Some(Reverse(t)) = self.ready.pop() else {
                break;
            };
            self.in_ready[t as usize] = false;
            if self.is_enabled(t) {
                self.fire(now, TransitionId(t))?;
            }
        }
        Ok(())
    }

    /// Begins the mission: marks the root's Begin and runs to quiescence. Returns the actions
    /// dispatched.
    pub fn start(&mut self, now: Nanos) -> Result<Vec<Action>, PlayerError> {
        self.add_token(self.root.begin)?;
        self.started = true;
        self.settle(now)?;
        Ok(std::mem::take(&mut self.actions))
    }

    /// Processes one input at time `now` and runs to quiescence; returns the actions
    /// dispatched.
    pub fn input(&mut self, now: Nanos, input: Input) -> Result<Vec<Action>, PlayerError> {
        self.log(TraceEntry::Input {
            at: now,
            input: input.clone(),
        });
        if self.paused
            && !matches!(
                input,
                Input::Operator {
                    command: Command::Resume
                }
            )
        {
            self.queued.push_back((now, input));
            return Ok(Vec::new());
        }
        match input {
            Input::Event { task, event } => self.event(now, task, event)?,
            Input::Operator {
                command: Command::Pause,
            } => self.paused = true,
            Input::Operator {
                command: Command::Resume,
            } => {
                self.paused = false;
                self.settle(now)?;
                // The queued inputs in order, up to a queued Pause: what follows it stays
                // queued for the next Resume (nothing is dropped).
                while !self.paused {
                    let Some((_, q)) = self.queued.pop_front() else {
                        break;
                    };
                    match q {
                        Input::Event { task, event } => self.event(now, task, event)?,
                        Input::Operator {
                            command: Command::Abort,
                        } => self.abort(now)?,
                        Input::Operator {
                            command: Command::Pause,
                        } => self.paused = true,
                        Input::Operator {
                            command: Command::Resume,
                        } => {}
                    }
                }
            }
            Input::Operator {
                command: Command::Abort,
            } => self.abort(now)?,
        }
        self.settle(now)?;
        Ok(std::mem::take(&mut self.actions))
    }

    fn event(
        &mut self,
        now: Nanos,
        task: TaskId,
        event: Cow<'static, str>,
    ) -> Result<(), PlayerError> {
        let t = self
            .slots
            .get(&(task, event.clone()))
            .and_then(|&slot| self.waiting[slot as usize].iter().min().copied());
        match t {
            Some(t) => {
                self.fire(now, TransitionId(t))?;
                self.settle(now)
            }
            // Known to the net but awaited by nobody now: a stale event (a completion that
            // raced a disable), dropped.
            None if self.slots.contains_key(&(task, event.clone())) => {
                self.stats.dropped += 1;
                self.log(TraceEntry::Dropped {
                    at: now,
                    input: Input::Event { task, event },
                });
                Ok(())
            }
            // No transition of the net ever takes it: a misspelt event, a task id that is not
            // in the mission, an architecture that does not match the catalog.
            None => {
                self.stats.unexpected += 1;
                self.log(TraceEntry::Unexpected {
                    at: now,
                    input: Input::Event { task, event },
                });
                Ok(())
            }
        }
    }

    fn abort(&mut self, now: Nanos) -> Result<(), PlayerError> {
        if self.started && self.finished().is_none() && !self.marking.contains(self.root.abort) {
            self.add_token(self.root.abort)?;
            self.log(TraceEntry::Aborted { at: now });
            self.settle(now)
        } else {
            self.stats.dropped += 1;
            self.log(TraceEntry::Dropped {
                at: now,
                input: Input::Operator {
                    command: Command::Abort,
                },
            });
            Ok(())
        }
    }

    /// The earliest pending executive timer.
    pub fn next_timer(&self) -> Option<Nanos> {
        self.timers.keys().next().map(|&(t, _)| t)
    }

    /// Expires every executive timer due at or before `now` (as `expired` events, in time
    /// order) and runs to quiescence.
    pub fn advance(&mut self, now: Nanos) -> Result<Vec<Action>, PlayerError> {
        while let Some(&(due, task)) = self.timers.keys().next() {
            if due > now || self.paused {
                break;
            }
            self.timers.remove(&(due, task));
            self.log(TraceEntry::TimerExpired { at: due, task });
            self.event(due, task, Cow::Borrowed("expired"))?;
        }
        Ok(std::mem::take(&mut self.actions))
    }

    /// How the mission ended, once it has.
    pub fn finished(&self) -> Option<Outcome> {
        if self.marking.contains(self.root.ok) {
            Some(Outcome::Ok)
        } else if self.marking.contains(self.root.fail) {
            Some(Outcome::Fail)
        } else if self.marking.contains(self.root.aborted) {
            Some(Outcome::Aborted)
        } else {
            None
        }
    }

    /// Tasks whose primitive is enabled now (enabled and not yet disabled).
    pub fn active_tasks(&self) -> Vec<TaskId> {
        let mut out: BTreeSet<TaskId> = BTreeSet::new();
        for ((task, _), &slot) in &self.slots {
            if !self.waiting[slot as usize].is_empty() {
                out.insert(*task);
            }
        }
        out.into_iter().collect()
    }

    /// The current marking.
    pub fn marking(&self) -> &Marking {
        &self.marking
    }
    /// The trace so far.
    pub fn trace(&self) -> &[TraceEntry] {
        &self.trace
    }
    /// Counters.
    pub fn stats(&self) -> &PlayerStats {
        &self.stats
    }
    /// Whether the player is paused.
    pub fn is_paused(&self) -> bool {
        self.paused
    }

    /// Inputs waiting for a `Resume`.
    pub fn queued(&self) -> usize {
        self.queued.len()
    }
}
