//! Task-net templates: the nets of primitive tasks, built-in or user-defined, and their
//! certification (exhaustive verification before they may be compounded).

use std::borrow::Cow;
use std::sync::{Arc, OnceLock};

use serde::{Deserialize, Serialize};

use crate::net::{Interface, LocalName, Net, Origin, OriginId, OriginKind, PlaceId, Task, Trigger};
use crate::verify::{self, Report, VerifyOptions};
use mission::{Action, TaskId, TaskOutcome, Verb};

/// The built-in kinds of primitive tasks (see `docs/petri.md` for their nets).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PrimitiveKind {
    /// Enable a primitive, wait for its `ok` or `fail` event, disable it (`Goto`, `Grasp`).
    Action,
    /// A continuous behaviour: runs until aborted, or until its `fail` event
    /// (`KeepAltitude`, `StationKeeping`).
    Behaviour,
    /// An instantaneous command that always ends ok (`Vehicle(ON)`, `Lights(OFF)`).
    Command,
    /// A monitor: ends ok when its condition becomes true (`ok` event), fail if the monitor
    /// itself fails (`fail` event) (`WaterLeakage`, `HeartBeat(T)`).
    Condition,
    /// A timer run by the executive: ends ok on its `expired` event (`Timeout(T)`).
    Timer,
    /// A constant that ends ok at once (`True()`).
    ConstantOk,
    /// A constant that ends with a failure at once (`False()`).
    ConstantFail,
}

impl PrimitiveKind {
    /// All kinds.
    pub const ALL: [PrimitiveKind; 7] = [
        PrimitiveKind::Action,
        PrimitiveKind::Behaviour,
        PrimitiveKind::Command,
        PrimitiveKind::Condition,
        PrimitiveKind::Timer,
        PrimitiveKind::ConstantOk,
        PrimitiveKind::ConstantFail,
    ];

    /// The kind's name as used in catalogs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            PrimitiveKind::Action => "action",
            PrimitiveKind::Behaviour => "behaviour",
            PrimitiveKind::Command => "command",
            PrimitiveKind::Condition => "condition",
            PrimitiveKind::Timer => "timer",
            PrimitiveKind::ConstantOk => "constant_ok",
            PrimitiveKind::ConstantFail => "constant_fail",
        }
    }

    /// The uncertified template of this kind.
    pub fn template(self) -> Template {
        let mut b = TemplateBuilder::new(
            self.name(),
            self != PrimitiveKind::ConstantOk && self != PrimitiveKind::ConstantFail,
        );
        let i = b.interface();
        // Kinds that run between Begin and their end: `begin` enables the primitive, `abort`
        // disables it and acknowledges; they differ only in how they end on their own.
        const OK: &str = TaskOutcome::Ok.event();
        const FAIL: &str = TaskOutcome::Fail.event();
        let endings: &[(&'static str, &'static str, Option<Verb>, PlaceId)] = match self {
            PrimitiveKind::Action | PrimitiveKind::Condition => &[
                (OK, OK, Some(Verb::Disable), i.ok),
                (FAIL, FAIL, Some(Verb::Disable), i.fail),
            ],
            PrimitiveKind::Behaviour => &[(FAIL, FAIL, Some(Verb::Disable), i.fail)],
            PrimitiveKind::Timer => &[("expired", "expired", None, i.ok)],
            _ => &[],
        };
        match self {
            PrimitiveKind::Action
            | PrimitiveKind::Condition
            | PrimitiveKind::Behaviour
            | PrimitiveKind::Timer => {
                let run = b.place("run");
                b.transition(
                    "begin",
                    Trigger::Internal,
                    Some(Verb::Enable),
                    &[i.begin],
                    &[run],
                );
                for &(role, event, verb, out) in endings {
                    b.transition(role, b.event(event), verb, &[run], &[out]);
                }
                b.transition(
                    "abort",
                    Trigger::Internal,
                    Some(Verb::Disable),
                    &[run, i.abort],
                    &[i.aborted],
                );
            }
            PrimitiveKind::Command => {
                b.transition(
                    "execute",
                    Trigger::Internal,
                    Some(Verb::Execute),
                    &[i.begin],
                    &[i.ok],
                );
            }
            PrimitiveKind::ConstantOk => {
                b.transition("ok", Trigger::Internal, None, &[i.begin], &[i.ok]);
            }
            PrimitiveKind::ConstantFail => {
                b.transition("fail", Trigger::Internal, None, &[i.begin], &[i.fail]);
            }
        }
        b.finish()
    }

    /// The certified template of this kind (certified once per process).
    pub fn certified(self) -> Result<&'static CertifiedTemplate, &'static CertifyError> {
        static CACHE: OnceLock<Vec<Result<CertifiedTemplate, CertifyError>>> = OnceLock::new();
        let all = CACHE.get_or_init(|| {
            PrimitiveKind::ALL
                .iter()
                .map(|k| k.template().certify())
                .collect()
        });
        let idx = PrimitiveKind::ALL
            .iter()
            .position(|k| *k == self)
            .unwrap_or(0);
        all[idx].as_ref()
    }
}

/// The most general child block, used to verify operators: after `begin` it may end ok or
/// fail at any moment (environment choices), or take an Abort. Every certified task net
/// behaves, at its interface, like a restriction of this one.
pub fn abstract_child() -> Template {
    let mut t = PrimitiveKind::Action.template();
    t.name = "abstract".into();
    t
}

/// A task net that can be instantiated for each task of a mission: a net with one origin,
/// the five interface places, its rest marking, and at most one task slot (`TaskId(0)`)
/// that actions and events refer to.
#[derive(Clone, Debug, PartialEq)]
pub struct Template {
    /// The template's name (e.g. `action`, or a user's own kind).
    pub name: String,
    /// The net. Its tasks table holds the slot task (if any); all places and transitions
    /// belong to origin 0.
    pub net: Net,
    /// Its interface.
    pub interface: Interface,
}

/// What a certified template or task net is known to do, used to certify compositions.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Facts {
    /// From Begin, Ok can be reached without waiting for any event.
    pub instant_ok: bool,
    /// From Begin, Fail can be reached without waiting for any event.
    pub instant_fail: bool,
}

/// A template that passed exhaustive verification; only these can be instantiated.
#[derive(Clone, Debug)]
pub struct CertifiedTemplate {
    template: Template,
    name: Arc<str>,
    facts: Facts,
    report: Report,
}

impl CertifiedTemplate {
    /// The template.
    pub fn template(&self) -> &Template {
        &self.template
    }
    /// Its name, shared by every task built from it.
    pub fn name_arc(&self) -> Arc<str> {
        self.name.clone()
    }
    /// What it is known to do.
    pub fn facts(&self) -> Facts {
        self.facts
    }
    /// The verification report that certified it.
    pub fn report(&self) -> &Report {
        &self.report
    }
}

/// Why a template could not be certified.
#[derive(Debug, Clone, thiserror::Error)]
pub enum CertifyError {
    /// The template's structure is malformed.
    #[error("template `{name}` is malformed: {reason}")]
    Malformed {
        /// Template name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A property failed; the report holds the counterexample.
    #[error("template `{name}` fails verification:\n{}", report.render_violations())]
    Failed {
        /// Template name.
        name: String,
        /// The full report with counterexamples.
        report: Box<Report>,
    },
}

impl Template {
    /// Verifies the template exhaustively; returns a certified template or the reason why not.
    pub fn certify(self) -> Result<CertifiedTemplate, CertifyError> {
        let malformed = |reason: String| CertifyError::Malformed {
            name: self.name.clone(),
            reason,
        };
        self.net.validate().map_err(|e| malformed(e.to_string()))?;
        if self.net.tasks.len() > 1 {
            return Err(malformed("a template has at most one task slot".into()));
        }
        if self.net.origins.len() != 1 {
            return Err(malformed("a template has exactly one origin".into()));
        }
        let report = verify::verify(&self.net, &self.interface, &VerifyOptions::default());
        if !report.is_proved() {
            return Err(CertifyError::Failed {
                name: self.name.clone(),
                report: Box::new(report),
            });
        }
        let facts = verify::instant_facts(&self.net, &self.interface);
        Ok(CertifiedTemplate {
            name: self.name.as_str().into(),
            template: self,
            facts,
            report,
        })
    }
}

/// Builds a template by hand (for user-defined task kinds).
pub struct TemplateBuilder {
    net: Net,
    iface: Interface,
    has_task: bool,
}

impl TemplateBuilder {
    /// A template with the five interface places; `with_task` gives it a task slot that
    /// actions and events can refer to.
    pub fn new(name: &str, with_task: bool) -> Self {
        let mut net = Net::new();
        let o = net.add_origin(Origin {
            label: Cow::Owned(name.to_string()),
            kind: OriginKind::Task,
            span: None,
            parent: None,
        });
        let iface = interface_places(&mut net, o);
        net.record_interface(o, iface);
        if with_task {
            net.add_task(Task {
                primitive: name.into(),
                template: name.into(),
                args: vec![],
                origin: o,
            });
        }
        Self {
            net,
            iface,
            has_task: with_task,
        }
    }
    /// The interface places.
    pub fn interface(&self) -> Interface {
        self.iface
    }
    /// Adds an internal place.
    pub fn place(&mut self, role: impl Into<Cow<'static, str>>) -> PlaceId {
        self.net.add_place(OriginId(0), LocalName::new(role))
    }
    /// Marks a place at rest.
    pub fn rest_token(&mut self, p: PlaceId) {
        self.net.add_rest_token(p);
    }
    /// A trigger on an event of the task slot.
    pub fn event(&self, name: &'static str) -> Trigger {
        Trigger::Event {
            task: TaskId(0),
            event: Cow::Borrowed(name),
        }
    }
    /// A trigger on an event with an owned name.
    pub fn event_named(&self, name: String) -> Trigger {
        Trigger::Event {
            task: TaskId(0),
            event: Cow::Owned(name),
        }
    }
    /// Adds a transition; `verb` dispatches an action on the task slot.
    pub fn transition(
        &mut self,
        role: impl Into<Cow<'static, str>>,
        trigger: Trigger,
        verb: Option<Verb>,
        pre: &[PlaceId],
        post: &[PlaceId],
    ) {
        let action = verb.filter(|_| self.has_task).map(|verb| Action {
            task: TaskId(0),
            verb,
        });
        self.net.add_transition(
            OriginId(0),
            LocalName::new(role),
            trigger,
            action,
            pre,
            post,
        );
    }
    /// The template (not yet certified).
    pub fn finish(self) -> Template {
        let name = self.net.origins[0].label.to_string();
        Template {
            name,
            net: self.net,
            interface: self.iface,
        }
    }
}

/// Adds the five interface places of a block to `net`.
pub(crate) fn interface_places(net: &mut Net, o: OriginId) -> Interface {
    Interface {
        begin: net.add_place(o, LocalName::new("begin")),
        abort: net.add_place(o, LocalName::new("abort")),
        ok: net.add_place(o, LocalName::new("ok")),
        fail: net.add_place(o, LocalName::new("fail")),
        aborted: net.add_place(o, LocalName::new("aborted")),
    }
}
