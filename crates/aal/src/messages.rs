//! What crosses the AAL: fixed-size `#[repr(C)]` messages that iceoryx2 moves zero-copy.

use std::borrow::Cow;

use iceoryx2::prelude::ZeroCopySend;
use mission::{Action, Arg, Input, TaskId, TaskOutcome, Verb};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::Error;

/// Bytes in a [`Name`].
pub const NAME_LEN: usize = 32;
/// Bytes in a [`Text`]: a target characterisation with its appearance cropped from the
/// mosaic fits, up to the largest grid (`…;appearance=16x16:BASE64`, about 400 bytes; a
/// grid is 16 cells along and as many across as the region's aspect gives, so a nearly
/// square region on a mosaic needs more than the 16 × 10 of a 0.3 × 0.19 m box).
pub const TEXT_LEN: usize = 512;
/// Arguments an action carries at most.
pub const MAX_ARGS: usize = 8;
/// Primitives an architecture can announce.
pub const MAX_PRIMITIVES: usize = 64;

/// A UTF-8 string of at most `N` bytes, NUL-padded.
#[repr(C)]
#[derive(Clone, Copy, PartialEq, Eq, Hash, ZeroCopySend)]
pub struct FixedStr<const N: usize> {
    bytes: [u8; N],
}

/// Primitive, event and architecture names.
pub type Name = FixedStr<NAME_LEN>;
/// Symbols and strings in arguments, failure reasons.
pub type Text = FixedStr<TEXT_LEN>;

impl<const N: usize> Default for FixedStr<N> {
    fn default() -> Self {
        Self { bytes: [0; N] }
    }
}

impl<const N: usize> FixedStr<N> {
    /// `s`; at most `N` bytes, no NUL.
    pub fn new(s: &str) -> Result<Self, Error> {
        if s.len() > N || s.contains('\0') {
            return Err(Error::TooLong {
                what: if N == NAME_LEN { "name" } else { "text" },
                value: s.to_owned(),
                max: N,
            });
        }
        let mut bytes = [0; N];
        bytes[..s.len()].copy_from_slice(s.as_bytes());
        Ok(Self { bytes })
    }

    /// `s` cut to at most `N` bytes at a character boundary.
    pub fn truncated(s: &str) -> Self {
        let mut cut = s.len().min(N);
        while !s.is_char_boundary(cut) {
            cut -= 1;
        }
        let s = &s[..cut];
        Self::new(s).unwrap_or_default()
    }

    /// The string (empty if the bytes are not UTF-8, which `new` never makes).
    pub fn as_str(&self) -> &str {
        let len = self.bytes.iter().position(|&b| b == 0).unwrap_or(N);
        std::str::from_utf8(&self.bytes[..len]).unwrap_or("")
    }
}

// On a byte stream (the Zenoh gateway) a fixed string is its text: a peer's string that does
// not fit, or holds a NUL, is refused rather than cut.
impl<const N: usize> Serialize for FixedStr<N> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de, const N: usize> Deserialize<'de> for FixedStr<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = Cow::<'de, str>::deserialize(d)?;
        Self::new(&s).map_err(serde::de::Error::custom)
    }
}

impl<const N: usize> std::fmt::Debug for FixedStr<N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

/// Kinds of [`ArgMsg`].
pub mod arg_kind {
    /// No argument in this slot.
    pub const NONE: u8 = 0;
    /// A number.
    pub const NUMBER: u8 = 1;
    /// A symbolic constant (`ON`, `USBL`).
    pub const SYMBOL: u8 = 2;
    /// A string.
    pub const TEXT: u8 = 3;
}

/// One argument of an action.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
pub struct ArgMsg {
    /// One of [`arg_kind`].
    pub kind: u8,
    _pad: [u8; 7],
    /// The number, for [`arg_kind::NUMBER`].
    pub number: f64,
    /// The symbol or string.
    pub text: Text,
}

impl ArgMsg {
    /// A number.
    pub fn number(x: f64) -> Self {
        Self {
            kind: arg_kind::NUMBER,
            number: x,
            ..Self::default()
        }
    }

    /// A symbolic constant (`ON`, `USBL`).
    pub fn symbol(s: &str) -> Result<Self, Error> {
        Ok(Self {
            kind: arg_kind::SYMBOL,
            text: Text::new(s)?,
            ..Self::default()
        })
    }

    /// A string.
    pub fn text(s: &str) -> Result<Self, Error> {
        Ok(Self {
            kind: arg_kind::TEXT,
            text: Text::new(s)?,
            ..Self::default()
        })
    }

    /// The argument as the net has it.
    pub fn to_arg(&self) -> Option<Arg> {
        match self.kind {
            arg_kind::NUMBER => Some(Arg::Number(self.number)),
            arg_kind::SYMBOL => Some(Arg::Symbol(self.text.as_str().to_owned())),
            arg_kind::TEXT => Some(Arg::Text(self.text.as_str().to_owned())),
            _ => None,
        }
    }
}

/// Verbs on the wire.
pub mod verb {
    /// Start a primitive.
    pub const ENABLE: u8 = 1;
    /// Stop it.
    pub const DISABLE: u8 = 2;
    /// Run a command.
    pub const EXECUTE: u8 = 3;
}

/// The wire code of a verb.
fn verb_code(v: Verb) -> u8 {
    match v {
        Verb::Enable => verb::ENABLE,
        Verb::Disable => verb::DISABLE,
        Verb::Execute => verb::EXECUTE,
    }
}

/// An action: enable or disable a primitive instance, or run a command.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
pub struct ActionMsg {
    /// Per link, from 1.
    pub seq: u64,
    /// When the executive dispatched it (its clock).
    pub stamp: u64,
    /// The task instance; events about it carry the same id.
    pub task: u32,
    /// One of [`verb`].
    pub verb: u8,
    /// Arguments used in `args`.
    pub nargs: u8,
    _pad: [u8; 2],
    /// The primitive, e.g. `Goto`.
    pub primitive: Name,
    /// Resolved arguments.
    pub args: [ArgMsg; MAX_ARGS],
}

impl ActionMsg {
    /// An action for task `task` of `primitive` with these arguments (at most [`MAX_ARGS`]).
    pub fn new(task: u32, verb: Verb, primitive: &str, args: &[ArgMsg]) -> Result<Self, Error> {
        if args.len() > MAX_ARGS {
            return Err(Error::TooManyArgs {
                primitive: primitive.to_owned(),
                count: args.len(),
            });
        }
        let mut msg = Self {
            task,
            verb: verb_code(verb),
            primitive: Name::new(primitive)?,
            nargs: args.len() as u8,
            ..Self::default()
        };
        msg.args[..args.len()].copy_from_slice(args);
        Ok(msg)
    }

    /// The message for `action` on a task of `primitive` with its resolved `args` (the
    /// compiled net's task), stamped `stamp`. An unbound parameter is refused.
    pub fn for_task(
        action: &Action,
        primitive: &str,
        args: &[Arg],
        stamp: u64,
    ) -> Result<Self, Error> {
        let mut msg = ActionMsg {
            stamp,
            task: action.task.0,
            verb: verb_code(action.verb),
            primitive: Name::new(primitive)?,
            ..ActionMsg::default()
        };
        if args.len() > MAX_ARGS {
            return Err(Error::TooManyArgs {
                primitive: primitive.to_owned(),
                count: args.len(),
            });
        }
        for (slot, arg) in msg.args.iter_mut().zip(args) {
            *slot = match arg {
                Arg::Number(x) => ArgMsg::number(*x),
                Arg::Symbol(s) => ArgMsg::symbol(s)?,
                Arg::Text(s) => ArgMsg::text(s)?,
                Arg::Param(p) => {
                    return Err(Error::Unbound {
                        primitive: primitive.to_owned(),
                        param: p.clone(),
                    });
                }
            };
        }
        msg.nargs = args.len() as u8;
        Ok(msg)
    }

    /// The verb, or the unknown code a peer sent (an architecture must report it, not
    /// ignore it: it answers with a `fail` whose reason names the code).
    pub fn kind(&self) -> Result<Verb, u8> {
        match self.verb {
            verb::ENABLE => Ok(Verb::Enable),
            verb::DISABLE => Ok(Verb::Disable),
            verb::EXECUTE => Ok(Verb::Execute),
            other => Err(other),
        }
    }

    /// The arguments.
    pub fn args(&self) -> impl Iterator<Item = Arg> + '_ {
        self.args[..usize::from(self.nargs).min(MAX_ARGS)]
            .iter()
            .filter_map(ArgMsg::to_arg)
    }

    /// Argument `i` if it is a number.
    pub fn number_arg(&self, i: usize) -> Option<f64> {
        match self.args().nth(i)? {
            Arg::Number(x) => Some(x),
            _ => None,
        }
    }

    /// Argument `i` if it is a symbol or a string.
    pub fn text_arg(&self, i: usize) -> Option<String> {
        match self.args().nth(i)? {
            Arg::Text(s) | Arg::Symbol(s) => Some(s),
            _ => None,
        }
    }

    /// The first numeric argument, or `default`.
    pub fn number(&self, index: usize, default: f64) -> f64 {
        self.args
            .get(index)
            .filter(|a| a.kind == arg_kind::NUMBER && index < usize::from(self.nargs))
            .map_or(default, |a| a.number)
    }
}

/// An event from an architecture about a task instance.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
pub struct EventMsg {
    /// Per link, from 1.
    pub seq: u64,
    /// When it happened (the architecture's clock).
    pub stamp: u64,
    /// The task instance the action named.
    pub task: u32,
    _pad: u32,
    /// The event: `ok`, `fail`, or a template's own event.
    pub event: Name,
    /// Why, for a failure (`timeout`, `unreachable`, `lost navigation`); may be empty.
    pub reason: Text,
}

impl EventMsg {
    /// Event `event` about `task`, with a reason (cut to [`TEXT_LEN`] bytes).
    pub fn new(task: TaskId, event: &str, reason: &str, stamp: u64) -> Result<Self, Error> {
        Ok(Self {
            stamp,
            task: task.0,
            event: Name::new(event)?,
            reason: Text::truncated(reason),
            ..Self::default()
        })
    }

    /// `task` ended with `outcome`; `reason` says why (cut to [`TEXT_LEN`] bytes).
    pub fn outcome(task: TaskId, outcome: TaskOutcome, reason: &str, stamp: u64) -> Self {
        Self {
            stamp,
            task: task.0,
            event: Name::truncated(outcome.event()),
            reason: Text::truncated(reason),
            ..Self::default()
        }
    }

    /// The player's input for this event.
    pub fn to_input(&self) -> Input {
        let event = match TaskOutcome::from_event(self.event.as_str()) {
            Some(o) => Cow::Borrowed(o.event()),
            None => Cow::Owned(self.event.as_str().to_owned()),
        };
        Input::Event {
            task: TaskId(self.task),
            event,
        }
    }
}

/// What an architecture announces when it starts (kept as history for late subscribers).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
pub struct Hello {
    /// The architecture (`vehicle`, `arm`).
    pub architecture: Name,
    /// Process id, for the operator.
    pub pid: u32,
    /// Used entries of `primitives`.
    pub count: u32,
    /// The primitives it executes.
    pub primitives: [Name; MAX_PRIMITIVES],
}

impl Hello {
    /// The hello of `architecture` providing `primitives`.
    pub fn new(architecture: &str, primitives: &[&str]) -> Result<Self, Error> {
        if primitives.len() > MAX_PRIMITIVES {
            return Err(Error::TooLong {
                what: "primitive list",
                value: format!("{} primitives", primitives.len()),
                max: MAX_PRIMITIVES,
            });
        }
        let mut hello = Hello {
            architecture: Name::new(architecture)?,
            pid: std::process::id(),
            count: primitives.len() as u32,
            primitives: [Name::default(); MAX_PRIMITIVES],
        };
        for (slot, p) in hello.primitives.iter_mut().zip(primitives) {
            *slot = Name::new(p)?;
        }
        Ok(hello)
    }

    /// The primitives.
    pub fn primitives(&self) -> impl Iterator<Item = &str> {
        self.primitives[..(self.count as usize).min(MAX_PRIMITIVES)]
            .iter()
            .map(Name::as_str)
    }
}

/// A hello on a byte stream: the used primitives only.
#[derive(Serialize, Deserialize)]
struct HelloWire<'a> {
    architecture: Name,
    pid: u32,
    #[serde(borrow)]
    primitives: Vec<Cow<'a, str>>,
}

impl Serialize for Hello {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        HelloWire {
            architecture: self.architecture,
            pid: self.pid,
            primitives: self.primitives().map(Cow::Borrowed).collect(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for Hello {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let w = HelloWire::deserialize(d)?;
        let names: Vec<&str> = w.primitives.iter().map(|p| p.as_ref()).collect();
        let mut hello =
            Hello::new(w.architecture.as_str(), &names).map_err(serde::de::Error::custom)?;
        hello.pid = w.pid;
        Ok(hello)
    }
}

/// Operator commands on the wire.
pub mod operator {
    /// Stop firing; inputs are queued.
    pub const PAUSE: u8 = 1;
    /// Go on.
    pub const RESUME: u8 = 2;
    /// Abort the mission through its own structure.
    pub const ABORT: u8 = 3;
}

/// A command from an operator (HMI, `rauvi-cli`, a supervisor).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize)]
pub struct OperatorMsg {
    /// One of [`operator`].
    pub command: u8,
    #[serde(skip)]
    _pad: [u8; 7],
    /// Who sent it, for the trace.
    pub who: Name,
}

impl OperatorMsg {
    /// The message for `command`, from `who`.
    pub fn new(command: mission::Command, who: &str) -> Self {
        Self {
            command: match command {
                mission::Command::Pause => operator::PAUSE,
                mission::Command::Resume => operator::RESUME,
                mission::Command::Abort => operator::ABORT,
            },
            who: Name::truncated(who),
            ..Self::default()
        }
    }

    /// The player's command (`None` for an unknown code, which is dropped).
    pub fn command(&self) -> Option<mission::Command> {
        match self.command {
            operator::PAUSE => Some(mission::Command::Pause),
            operator::RESUME => Some(mission::Command::Resume),
            operator::ABORT => Some(mission::Command::Abort),
            _ => None,
        }
    }
}
