//! Primitives as units: one type per primitive behind [`Primitive`] (its catalog entry,
//! start from the action's arguments, one step per control cycle, the outcome with a reason),
//! the list of an architecture's primitives given once to [`primitives!`](crate::primitives)
//! (which writes the dispatch, [`Dispatch`]), and the skeleton both built-in architectures
//! share, [`Tasks`]: the running instances, what each verb does, the refusals with their
//! reasons, the ended instances' events.
//!
//! A primitive sees its architecture through a context `Cx` of the architecture's own (its
//! navigation, its axes, its I/O); the skeleton knows nothing of it.

use mission::{Nanos, PrimitiveSpec, TaskId, TaskOutcome, Verb};

use crate::architecture::Ended;
use crate::messages::{ActionMsg, EventMsg};

/// How a primitive instance ended, with the reason (for the operator and the log; may be
/// empty for an ok): what a built-in primitive's step returns, and what an
/// [`Architecture`](crate::Architecture)'s [`Ended`] becomes (`From`); [`Outcome::event`] is
/// its one way onto the link.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// Ok or fail.
    pub outcome: TaskOutcome,
    /// Why.
    pub reason: String,
}

impl Outcome {
    /// It did what it was asked.
    pub fn ok() -> Self {
        Self::ok_because(String::new())
    }

    /// It did what it was asked (a condition that became true: what it saw).
    pub fn ok_because(reason: impl Into<String>) -> Self {
        Self {
            outcome: TaskOutcome::Ok,
            reason: reason.into(),
        }
    }

    /// It could not; why.
    pub fn fail(reason: impl Into<String>) -> Self {
        Self {
            outcome: TaskOutcome::Fail,
            reason: reason.into(),
        }
    }

    /// The event that tells the executive instance `task` ended so, stamped `now`.
    pub fn event(&self, task: TaskId, now: Nanos) -> EventMsg {
        EventMsg::outcome(task, self.outcome, &self.reason, now)
    }
}

impl From<Ended> for Outcome {
    fn from(e: Ended) -> Self {
        match e {
            Ended::Ok => Outcome::ok(),
            Ended::Fail(reason) => Outcome::fail(reason),
        }
    }
}

/// What a running instance knows of itself at a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tick {
    /// The control cycle's time.
    pub now: Nanos,
    /// When the instance was enabled.
    pub started: Nanos,
    /// Its place among the instances enabled so far (1, 2, …): the most recent claimant of
    /// an axis drives it.
    pub order: u64,
    /// The instance.
    pub task: TaskId,
}

impl Tick {
    /// Nanoseconds since the instance was enabled.
    pub fn elapsed(&self) -> Nanos {
        self.now.saturating_sub(self.started)
    }
}

/// One primitive of an architecture, run in context `Cx`.
pub trait Primitive<Cx: ?Sized>: Sized {
    /// Its catalog entry: name, kind, documentation, parameters. A `command` (the kind) is
    /// executed, the others enabled.
    const SPEC: PrimitiveSpec;

    /// Starts an instance from the action's arguments at `now`, or says why it cannot. A
    /// command does all it does here: it is never stepped.
    fn start(action: &ActionMsg, now: Nanos, cx: &mut Cx) -> Result<Self, String>;

    /// One control cycle of a running instance; its outcome once it has ended (an ended
    /// instance stops driving; its disable comes from the executive later).
    fn step(&mut self, tick: &Tick, cx: &mut Cx) -> Option<Outcome>;
}

/// An architecture's primitives as one type: written by [`primitives!`](crate::primitives)
/// from the list of its units.
pub trait Dispatch<Cx: ?Sized>: Sized {
    /// The catalog entries, in the list's order.
    const SPECS: &'static [PrimitiveSpec];

    /// Starts primitive `name` as `verb` asks: `None` when no primitive of that name is
    /// run that way (a command enabled, an action executed, an unknown name).
    fn start(
        name: &str,
        verb: Verb,
        action: &ActionMsg,
        now: Nanos,
        cx: &mut Cx,
    ) -> Option<Result<Self, String>>;

    /// One step of the instance.
    fn step(&mut self, tick: &Tick, cx: &mut Cx) -> Option<Outcome>;

    /// The names, in the list's order (what the architecture announces in its hello).
    fn names() -> Vec<&'static str> {
        Self::SPECS.iter().map(|s| s.name).collect()
    }
}

/// Whether `spec` is run by `verb`: commands are executed, everything else enabled.
pub fn runs_as(spec: &PrimitiveSpec, verb: Verb) -> bool {
    (spec.kind == "command") == (verb == Verb::Execute)
}

/// Writes an architecture's primitive type from the list of its units: an enum with one
/// variant per unit and its [`Dispatch`] impl for context `$cx`.
///
/// ```ignore
/// aal::primitives! {
///     /// The vehicle's primitives.
///     pub enum VehiclePrimitive for Cx<'_> {
///         Goto(goto::Goto),
///         Surface(surface::Surface),
///     }
/// }
/// ```
#[macro_export]
macro_rules! primitives {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident for $cx:ty {
            $($variant:ident($unit:ty)),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $(
                #[doc = concat!("`", stringify!($variant), "`.")]
                $variant($unit),
            )+
        }

        impl $crate::Dispatch<$cx> for $name {
            const SPECS: &'static [$crate::__mission::PrimitiveSpec] =
                &[$(<$unit as $crate::Primitive<$cx>>::SPEC),+];

            fn start(
                name: &str,
                verb: $crate::__mission::Verb,
                action: &$crate::ActionMsg,
                now: $crate::__mission::Nanos,
                cx: &mut $cx,
            ) -> ::core::option::Option<::core::result::Result<Self, ::std::string::String>> {
                $(
                    let spec = &<$unit as $crate::Primitive<$cx>>::SPEC;
                    if spec.name == name && $crate::runs_as(spec, verb) {
                        return ::core::option::Option::Some(
                            <$unit as $crate::Primitive<$cx>>::start(action, now, cx)
                                .map($name::$variant),
                        );
                    }
                )+
                ::core::option::Option::None
            }

            fn step(
                &mut self,
                tick: &$crate::Tick,
                cx: &mut $cx,
            ) -> ::core::option::Option<$crate::Outcome> {
                match self {
                    $($name::$variant(p) => $crate::Primitive::<$cx>::step(p, tick, cx),)+
                }
            }
        }
    };
}

/// A running primitive instance.
#[derive(Clone, Debug)]
pub struct Instance<P> {
    /// The task it runs for.
    pub task: TaskId,
    /// The primitive's state.
    pub primitive: P,
    /// When it was enabled.
    pub started: Nanos,
    /// Its place among the instances enabled so far.
    pub order: u64,
}

/// What an action did.
#[derive(Clone, Debug, PartialEq)]
pub enum Handled {
    /// An instance was enabled.
    Enabled,
    /// An instance was disabled (or was not running).
    Disabled,
    /// A command ran.
    Executed,
    /// The action was refused; the `fail` event of its task says why.
    Refused(Box<EventMsg>),
}

/// The running instances of an architecture's primitives `P`, and what each verb does to
/// them: the skeleton shared by the built-in vehicle and arm architectures.
#[derive(Clone, Debug)]
pub struct Tasks<P> {
    /// The architecture's name in reasons (`vehicle`, `arm`).
    name: &'static str,
    active: Vec<Instance<P>>,
    order: u64,
}

impl<P> Tasks<P> {
    /// No instance running, for the architecture called `name`.
    pub fn new(name: &'static str) -> Self {
        Self {
            name,
            active: Vec::new(),
            order: 0,
        }
    }

    /// The tasks running now, in the order they were enabled.
    pub fn ids(&self) -> Vec<u32> {
        self.active.iter().map(|i| i.task.0).collect()
    }

    /// The instances running now, in the order they were enabled.
    pub fn iter(&self) -> impl Iterator<Item = &Instance<P>> {
        self.active.iter()
    }

    /// Applies `a` at `now`: a disable stops its instance, an enable starts one (a
    /// re-enabled task starts afresh), an execute runs a command. Refused, with the reason in
    /// the task's `fail` event: a primitive the architecture does not run that way, bad
    /// arguments (the primitive's start says), a verb code it does not speak.
    pub fn handle<Cx: ?Sized>(&mut self, now: Nanos, a: &ActionMsg, cx: &mut Cx) -> Handled
    where
        P: Dispatch<Cx>,
    {
        let refuse =
            |why: String| Handled::Refused(Box::new(Outcome::fail(why).event(TaskId(a.task), now)));
        let name = a.primitive.as_str();
        let verb = match a.kind() {
            Ok(Verb::Disable) => {
                self.active.retain(|i| i.task.0 != a.task);
                return Handled::Disabled;
            }
            Ok(v) => v,
            // A code this architecture does not speak (a newer or broken executive): reported
            // as a failure of the task with the reason, never ignored.
            Err(code) => {
                return refuse(format!(
                    "unknown verb code {code} for {name}: the {} architecture speaks enable, disable and execute",
                    self.name
                ));
            }
        };
        match (P::start(name, verb, a, now, cx), verb) {
            (Some(Err(why)), _) => refuse(why),
            (Some(Ok(_)), Verb::Execute) => Handled::Executed,
            (Some(Ok(primitive)), _) => {
                self.order += 1;
                self.active.retain(|i| i.task.0 != a.task);
                self.active.push(Instance {
                    task: TaskId(a.task),
                    primitive,
                    started: now,
                    order: self.order,
                });
                Handled::Enabled
            }
            // A command the architecture does not run (the executive reports the failure;
            // the command's own net does not wait for it, so it counts as unexpected).
            (None, Verb::Execute) => refuse(format!(
                "the {} has no command {name}({})",
                self.name,
                a.text_arg(0).unwrap_or_default()
            )),
            (None, _) => refuse(format!(
                "primitive {name} is not provided by the {}",
                self.name
            )),
        }
    }

    /// Steps every running instance in the order they were enabled; the ended ones are
    /// removed, their outcomes pushed to `events`.
    pub fn step<Cx: ?Sized>(&mut self, now: Nanos, cx: &mut Cx, events: &mut Vec<EventMsg>)
    where
        P: Dispatch<Cx>,
    {
        self.active.retain_mut(|inst| {
            let tick = Tick {
                now,
                started: inst.started,
                order: inst.order,
                task: inst.task,
            };
            match inst.primitive.step(&tick, cx) {
                Some(o) => {
                    events.push(o.event(inst.task, now));
                    false
                }
                None => true,
            }
        });
    }

    /// Ends every running instance with the outcome `why` gives it (the vehicle's own
    /// surfacing on a lost link), pushing the events.
    pub fn end_all(
        &mut self,
        now: Nanos,
        events: &mut Vec<EventMsg>,
        mut why: impl FnMut(&P) -> Outcome,
    ) {
        for inst in self.active.drain(..) {
            let o = why(&inst.primitive);
            events.push(o.event(inst.task, now));
        }
    }
}
