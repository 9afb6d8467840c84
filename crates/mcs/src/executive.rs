//! The Mission Control System's loop: the player, fed by the AAL.
//!
//! [`Executive::run`] is event-driven: it blocks until an architecture's event, an operator's
//! command, a fault check or the next executive timer, feeds the player, and dispatches the
//! actions it fires. [`Executive::step`] does one non-blocking round for a lockstep
//! scheduler, at simulated time.

use std::collections::VecDeque;
use std::time::Duration;

use mcl::Catalog;
use mission::{Action, Arg, Input, Nanos, TaskId, TaskOutcome, Verb};
use petri::CertifiedNet;
use petri::Net;
use petri::player::{Outcome, Player, PlayerError};
use runtime::Clock;

use aal::{Error, ExecutiveLink, Fault, Incoming};

use crate::binding::{BindError, Bindings, Route, bind};
use crate::{action_message, fault_events};

/// How the executive reacts to faults.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct FaultPolicy {
    /// A silent architecture is treated like a dead one: its running primitives fail.
    pub fail_on_silence: bool,
}

impl Default for FaultPolicy {
    fn default() -> Self {
        Self {
            fail_on_silence: true,
        }
    }
}

/// What the operator is told.
#[derive(Clone, Debug, PartialEq)]
pub enum Notice {
    /// An architecture fault, and how many running primitives it failed.
    Fault {
        /// The fault.
        fault: Fault,
        /// Primitives ended as failed because of it.
        failed: usize,
    },
    /// An operator's command was applied.
    Operator {
        /// The command.
        command: mission::Command,
        /// Who sent it.
        who: String,
    },
    /// An architecture's event that came with a reason (a failure's `timeout`, `lost
    /// navigation`, ...).
    Event {
        /// The task.
        task: TaskId,
        /// The event (`fail`, ...).
        event: String,
        /// Why.
        reason: String,
    },
    /// A command the executive runs itself (`Logs(ON)`).
    Command {
        /// The task.
        task: TaskId,
        /// Its primitive.
        primitive: String,
        /// Its arguments.
        args: Vec<Arg>,
    },
}

/// Why the executive cannot run or stopped.
#[derive(Debug, thiserror::Error)]
pub enum ExecError {
    /// The architectures do not provide what the mission needs.
    #[error(transparent)]
    Bind(#[from] BindError),
    /// The mission has unbound parameters.
    #[error("the mission cannot run: unbound parameters {}", .0.join(", "))]
    Unbound(Vec<String>),
    /// The transport failed.
    #[error(transparent)]
    Aal(#[from] Error),
    /// The player refused (the net is not 1-safe: it was not verified).
    #[error(transparent)]
    Player(#[from] PlayerError),
}

/// The executive: one mission, its player, its link to the architectures.
pub struct Executive<'n> {
    net: &'n Net,
    player: Player<'n>,
    bindings: Bindings,
    link: ExecutiveLink,
    policy: FaultPolicy,
    notices: Vec<Notice>,
    /// Inputs the executive makes itself (failures of undeliverable primitives).
    pending: VecDeque<Input>,
    inbox: Vec<Incoming>,
}

impl<'n> Executive<'n> {
    /// Waits for every architecture's hello (at most `hello_timeout`), binds the mission's
    /// primitives and refuses the mission if any is missing or a parameter is unbound.
    pub fn new(
        net: &'n CertifiedNet,
        catalog: &Catalog,
        mut link: ExecutiveLink,
        hello_timeout: Duration,
        policy: FaultPolicy,
    ) -> Result<Self, ExecError> {
        let mut unbound: Vec<String> = net
            .net()
            .tasks()
            .iter()
            .flat_map(|t| t.args.iter())
            .filter_map(|a| match a {
                Arg::Param(p) => Some(p.clone()),
                _ => None,
            })
            .collect();
        unbound.sort();
        unbound.dedup();
        if !unbound.is_empty() {
            return Err(ExecError::Unbound(unbound));
        }
        let providers = link.providers(hello_timeout)?;
        let bindings = bind(net.net(), catalog, &providers)?;
        let player = Player::new(net)?;
        Ok(Self {
            net: net.net(),
            player,
            bindings,
            link,
            policy,
            notices: Vec::new(),
            pending: VecDeque::new(),
            inbox: Vec::new(),
        })
    }

    /// Starts the mission at `now`.
    pub fn start(&mut self, now: Nanos) -> Result<(), ExecError> {
        let actions = self.player.start(now)?;
        self.dispatch(now, actions)
    }

    /// One non-blocking round at `now`: everything that arrived, expired timers, the
    /// actions they cause. Returns the outcome once the mission has ended.
    pub fn step(&mut self, now: Nanos) -> Result<Option<Outcome>, ExecError> {
        let mut inbox = std::mem::take(&mut self.inbox);
        self.link.poll(&mut inbox)?;
        self.handle(now, &mut inbox)?;
        self.inbox = inbox;
        self.tick(now)
    }

    /// Expired timers and the inputs the executive made itself, at `now`; the outcome once
    /// the mission has ended.
    fn tick(&mut self, now: Nanos) -> Result<Option<Outcome>, ExecError> {
        let actions = self.player.advance(now)?;
        self.dispatch(now, actions)?;
        self.drain_pending(now)?;
        Ok(self.player.finished())
    }

    /// Runs the mission to its end on `clock`, blocking between inputs; gives up at `until`
    /// (then the operator should abort).
    ///
    /// The event path is [`ExecutiveLink::wait`] → the player → the actions' dispatch, with
    /// nothing in between: what arrived is taken in the same wake-up that found it.
    pub fn run(
        &mut self,
        clock: &dyn Clock,
        until: Option<Nanos>,
    ) -> Result<Option<Outcome>, ExecError> {
        loop {
            let now = clock.now();
            if let Some(outcome) = self.tick(now)? {
                return Ok(Some(outcome));
            }
            if until.is_some_and(|u| now >= u) {
                return Ok(None);
            }
            let next = [self.player.next_timer(), until]
                .into_iter()
                .flatten()
                .min()
                .map_or(Duration::from_millis(50), |t| {
                    Duration::from_nanos(t.saturating_sub(now))
                });
            let mut inbox = std::mem::take(&mut self.inbox);
            self.link.wait(next, &mut inbox)?;
            let now = clock.now();
            self.handle(now, &mut inbox)?;
            self.inbox = inbox;
        }
    }

    fn handle(&mut self, now: Nanos, inbox: &mut Vec<Incoming>) -> Result<(), ExecError> {
        for incoming in inbox.drain(..) {
            match incoming {
                Incoming::Event { event, .. } => {
                    if !event.reason.as_str().is_empty() {
                        self.notices.push(Notice::Event {
                            task: TaskId(event.task),
                            event: event.event.as_str().to_string(),
                            reason: event.reason.as_str().to_string(),
                        });
                    }
                    let actions = self.player.input(now, event.to_input())?;
                    self.dispatch(now, actions)?;
                }
                Incoming::Operator { command, who } => {
                    self.notices.push(Notice::Operator {
                        command,
                        who: who.clone(),
                    });
                    let actions = self.player.input(now, Input::Operator { command })?;
                    self.dispatch(now, actions)?;
                }
                Incoming::Fault(fault) => {
                    let architecture = match &fault {
                        Fault::Dead { architecture } => Some(architecture),
                        Fault::Silent { architecture, .. } if self.policy.fail_on_silence => {
                            Some(architecture)
                        }
                        Fault::Silent { .. } => None,
                    };
                    let n = architecture
                        .and_then(|a| self.bindings.architectures().iter().position(|x| x == a));
                    let inputs = match n {
                        Some(n) => {
                            fault_events(self.net, &self.bindings, n, &self.player.active_tasks())
                        }
                        None => Vec::new(),
                    };
                    self.notices.push(Notice::Fault {
                        fault,
                        failed: inputs.len(),
                    });
                    self.pending.extend(inputs);
                }
            }
        }
        self.drain_pending(now)
    }

    fn drain_pending(&mut self, now: Nanos) -> Result<(), ExecError> {
        while let Some(input) = self.pending.pop_front() {
            let actions = self.player.input(now, input)?;
            self.dispatch(now, actions)?;
        }
        Ok(())
    }

    fn dispatch(&mut self, now: Nanos, actions: Vec<Action>) -> Result<(), ExecError> {
        for action in actions {
            match self.bindings.route(action.task) {
                Route::Architecture(n) => {
                    // An architecture that is silent, where silence counts as death, gets
                    // nothing more until it is heard again: what it is asked to start fails
                    // at once, like on a dead one.
                    let refused = self.policy.fail_on_silence && self.link.is_silent(n);
                    let msg = action_message(self.net, &action, now)?;
                    let sent = if refused {
                        Err(Error::PeerDead(self.bindings.architectures()[n].clone()))
                    } else {
                        self.link.send(n, msg)
                    };
                    match sent {
                        Ok(()) => {}
                        // A primitive that cannot start on a dead architecture fails at once.
                        Err(Error::PeerDead(_)) => {
                            if action.verb == Verb::Enable {
                                self.pending
                                    .push_back(Input::outcome(action.task, TaskOutcome::Fail));
                            }
                        }
                        Err(e) => return Err(e.into()),
                    }
                }
                Route::Executive => {
                    if action.verb == Verb::Execute {
                        let task = self.net.task(action.task);
                        self.notices.push(Notice::Command {
                            task: action.task,
                            primitive: task.primitive.to_string(),
                            args: task.args.clone(),
                        });
                    }
                }
            }
        }
        // One wake-up per architecture for the round's actions.
        self.link.flush()?;
        Ok(())
    }

    /// What the operator should be told since the last call.
    pub fn take_notices(&mut self) -> Vec<Notice> {
        std::mem::take(&mut self.notices)
    }

    /// The player (trace, marking, active tasks).
    pub fn player(&self) -> &Player<'n> {
        &self.player
    }

    /// The bindings.
    pub fn bindings(&self) -> &Bindings {
        &self.bindings
    }
}
