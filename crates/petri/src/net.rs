//! The Petri-net IR: places, transitions and arcs with dense ids, plus what the player needs.
//!
//! Arcs are stored flat (CSR): a transition keeps ranges into `pre_arcs` / `post_arcs`, so a
//! net with a million transitions costs two allocations, not two million.

use std::borrow::Cow;
use std::fmt;
use std::sync::Arc;

use mission::{Action, Arg, TaskId, Verb};
use serde::{Deserialize, Serialize};

macro_rules! id_type {
    ($(#[$m:meta])* $name:ident) => {
        $(#[$m])*
        #[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
        #[serde(transparent)]
        pub struct $name(pub u32);
        impl $name {
            /// The id as an index into the net's tables.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }
        }
    };
}

id_type!(
    /// A place of a net.
    PlaceId
);
id_type!(
    /// A transition of a net.
    TransitionId
);
id_type!(
    /// A node of the provenance tree: a task or a structure of the source.
    OriginId
);

/// A byte range in the source a net was compiled from.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Span {
    /// First byte.
    pub start: u32,
    /// One past the last byte.
    pub end: u32,
}

/// What kind of source element an origin is.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OriginKind {
    /// A primitive task (an instance of a template).
    Task,
    /// A control structure (an operator application).
    Structure,
}

/// Provenance: which task or structure of the source a place or transition comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Origin {
    /// Human label, e.g. `Goto(OBJECT_X, OBJECT_Y)` or `parallel-or`.
    pub label: Cow<'static, str>,
    /// Task or structure.
    pub kind: OriginKind,
    /// Where in the source, if the net came from a source.
    pub span: Option<Span>,
    /// The enclosing structure; `None` for the root.
    pub parent: Option<OriginId>,
}

/// A name local to an origin: a role plus an optional branch index (`w` + 2 → `w2`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LocalName {
    /// Role of the node in its template or operator, e.g. `begin`, `run`, `w_acked`.
    pub role: Cow<'static, str>,
    /// Branch index for n-ary operators ([`LocalName::NO_BRANCH`] for none).
    #[serde(default = "no_branch", skip_serializing_if = "is_no_branch")]
    pub branch: u32,
}

fn no_branch() -> u32 {
    LocalName::NO_BRANCH
}
fn is_no_branch(b: &u32) -> bool {
    *b == LocalName::NO_BRANCH
}

impl LocalName {
    /// The `branch` of a name without a branch index.
    pub const NO_BRANCH: u32 = u32::MAX;

    /// A name without a branch index.
    pub fn new(role: impl Into<Cow<'static, str>>) -> Self {
        Self {
            role: role.into(),
            branch: Self::NO_BRANCH,
        }
    }
    /// A name with a branch index.
    pub fn indexed(role: impl Into<Cow<'static, str>>, branch: usize) -> Self {
        Self {
            role: role.into(),
            branch: branch as u32,
        }
    }
}

impl fmt::Display for LocalName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.branch, self.role.split_once('_')) {
            (Self::NO_BRANCH, _) => f.write_str(&self.role),
            // A handshake transition `w_acked` of branch 2 reads `w2_acked`.
            (b, Some((head, tail))) if head == "w" => write!(f, "{head}{b}_{tail}"),
            (b, _) => write!(f, "{}{b}", self.role),
        }
    }
}

/// A place.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Place {
    /// The task or structure this place belongs to.
    pub origin: OriginId,
    /// Its name within that origin.
    pub name: LocalName,
}

/// What lets an enabled transition fire.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Trigger {
    /// Fires as soon as it is enabled (the player's own step).
    Internal,
    /// Fires when the environment reports `event` for `task` while the transition is enabled.
    /// The verifier treats it as a choice of the environment that may never happen.
    Event {
        /// The task instance the event belongs to.
        task: TaskId,
        /// The event's name, e.g. `ok`, `fail`, `expired`.
        event: Cow<'static, str>,
    },
}

impl Trigger {
    /// Whether the transition waits for the environment.
    pub fn is_event(&self) -> bool {
        matches!(self, Trigger::Event { .. })
    }
}

/// A transition.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// The task or structure this transition belongs to.
    pub origin: OriginId,
    /// Its name within that origin.
    pub name: LocalName,
    /// When it fires.
    pub trigger: Trigger,
    /// What it dispatches when it fires.
    pub action: Option<Action>,
    pub(crate) pre: (u32, u32),
    pub(crate) post: (u32, u32),
}

/// A primitive task instance: what the AAL needs to execute actions and route events.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Task {
    /// The primitive's name, e.g. `Goto`.
    pub primitive: Arc<str>,
    /// The template (primitive kind) the instance was built from, e.g. `action`.
    pub template: Arc<str>,
    /// Resolved arguments.
    pub args: Vec<Arg>,
    /// Where it comes from.
    pub origin: OriginId,
}

/// The interface every task and structure exposes.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Interface {
    /// Input: start the block.
    pub begin: PlaceId,
    /// Input: ask the block to stop.
    pub abort: PlaceId,
    /// Output: the block ended ok.
    pub ok: PlaceId,
    /// Output: the block ended with a failure.
    pub fail: PlaceId,
    /// Output: the block took its Abort and stopped (the acknowledgement of the abort race).
    pub aborted: PlaceId,
}

impl Interface {
    /// The five places in the order begin, abort, ok, fail, aborted.
    pub fn places(&self) -> [PlaceId; 5] {
        [self.begin, self.abort, self.ok, self.fail, self.aborted]
    }
}

/// A 1-safe place/transition net with provenance, tasks and an initial (rest) marking.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Net {
    pub(crate) places: Vec<Place>,
    pub(crate) transitions: Vec<Transition>,
    pub(crate) pre_arcs: Vec<PlaceId>,
    pub(crate) post_arcs: Vec<PlaceId>,
    pub(crate) origins: Vec<Origin>,
    pub(crate) tasks: Vec<Task>,
    /// Places marked in the rest marking.
    pub(crate) rest: Vec<PlaceId>,
    /// Interfaces of every task and structure, by origin (for re-entry checks and pictures).
    pub(crate) interfaces: Vec<(OriginId, Interface)>,
}

impl Net {
    /// An empty net.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of places.
    pub fn place_count(&self) -> usize {
        self.places.len()
    }
    /// Number of transitions.
    pub fn transition_count(&self) -> usize {
        self.transitions.len()
    }
    /// Number of arcs.
    pub fn arc_count(&self) -> usize {
        self.pre_arcs.len() + self.post_arcs.len()
    }

    /// All places with their ids.
    pub fn places(&self) -> impl ExactSizeIterator<Item = (PlaceId, &Place)> {
        self.places
            .iter()
            .enumerate()
            .map(|(i, p)| (PlaceId(i as u32), p))
    }
    /// All transitions with their ids.
    pub fn transitions(&self) -> impl ExactSizeIterator<Item = (TransitionId, &Transition)> {
        self.transitions
            .iter()
            .enumerate()
            .map(|(i, t)| (TransitionId(i as u32), t))
    }
    /// A place.
    pub fn place(&self, p: PlaceId) -> &Place {
        &self.places[p.index()]
    }
    /// A transition.
    pub fn transition(&self, t: TransitionId) -> &Transition {
        &self.transitions[t.index()]
    }
    /// Input places of a transition.
    pub fn pre(&self, t: TransitionId) -> &[PlaceId] {
        let (a, b) = self.transitions[t.index()].pre;
        &self.pre_arcs[a as usize..b as usize]
    }
    /// Output places of a transition.
    pub fn post(&self, t: TransitionId) -> &[PlaceId] {
        let (a, b) = self.transitions[t.index()].post;
        &self.post_arcs[a as usize..b as usize]
    }
    /// The provenance tree.
    pub fn origins(&self) -> &[Origin] {
        &self.origins
    }
    /// One origin.
    pub fn origin(&self, o: OriginId) -> &Origin {
        &self.origins[o.index()]
    }
    /// Task instances.
    pub fn tasks(&self) -> &[Task] {
        &self.tasks
    }
    /// One task instance.
    pub fn task(&self, t: TaskId) -> &Task {
        &self.tasks[t.index()]
    }
    /// Places marked at rest.
    pub fn rest_places(&self) -> &[PlaceId] {
        &self.rest
    }
    /// Interfaces of every task and structure.
    pub fn interfaces(&self) -> &[(OriginId, Interface)] {
        &self.interfaces
    }

    /// Adds an origin.
    pub(crate) fn add_origin(&mut self, origin: Origin) -> OriginId {
        self.origins.push(origin);
        OriginId((self.origins.len() - 1) as u32)
    }
    /// Adds a place.
    pub(crate) fn add_place(&mut self, origin: OriginId, name: LocalName) -> PlaceId {
        self.places.push(Place { origin, name });
        PlaceId((self.places.len() - 1) as u32)
    }
    /// Adds a task instance.
    pub(crate) fn add_task(&mut self, task: Task) -> TaskId {
        self.tasks.push(task);
        TaskId((self.tasks.len() - 1) as u32)
    }
    /// Adds a transition with its arcs.
    pub(crate) fn add_transition(
        &mut self,
        origin: OriginId,
        name: LocalName,
        trigger: Trigger,
        action: Option<Action>,
        pre: &[PlaceId],
        post: &[PlaceId],
    ) -> TransitionId {
        let a = self.pre_arcs.len() as u32;
        self.pre_arcs.extend_from_slice(pre);
        let b = self.post_arcs.len() as u32;
        self.post_arcs.extend_from_slice(post);
        self.transitions.push(Transition {
            origin,
            name,
            trigger,
            action,
            pre: (a, a + pre.len() as u32),
            post: (b, b + post.len() as u32),
        });
        TransitionId((self.transitions.len() - 1) as u32)
    }
    /// Replaces the input and output places of a transition (the old arcs are left unused).
    pub(crate) fn replace_arcs(&mut self, t: TransitionId, pre: &[PlaceId], post: &[PlaceId]) {
        let a = self.pre_arcs.len() as u32;
        self.pre_arcs.extend_from_slice(pre);
        let b = self.post_arcs.len() as u32;
        self.post_arcs.extend_from_slice(post);
        let tr = &mut self.transitions[t.index()];
        tr.pre = (a, a + pre.len() as u32);
        tr.post = (b, b + post.len() as u32);
    }

    /// Marks a place in the rest marking.
    pub(crate) fn add_rest_token(&mut self, p: PlaceId) {
        self.rest.push(p);
    }
    /// Records the interface of a task or structure.
    pub(crate) fn record_interface(&mut self, origin: OriginId, iface: Interface) {
        self.interfaces.push((origin, iface));
    }
    /// Sets the parent of an origin (structures are built bottom-up).
    pub(crate) fn set_parent(&mut self, child: OriginId, parent: OriginId) {
        self.origins[child.index()].parent = Some(parent);
    }

    /// Full dotted name of a place: `Goto(OBJECT_X, OBJECT_Y).begin`.
    pub fn place_name(&self, p: PlaceId) -> String {
        let pl = &self.places[p.index()];
        format!("{}.{}", self.origins[pl.origin.index()].label, pl.name)
    }

    /// Full name of a transition with what it waits for and dispatches:
    /// `Goto(OBJECT_X, OBJECT_Y).ok [on ok, disable Goto]`.
    pub fn transition_name(&self, t: TransitionId) -> String {
        let tr = &self.transitions[t.index()];
        let mut s = format!("{}.{}", self.origins[tr.origin.index()].label, tr.name);
        let mut extra = Vec::new();
        if let Trigger::Event { task, event } = &tr.trigger {
            extra.push(format!(
                "on {} {}",
                self.tasks[task.index()].primitive,
                event
            ));
        }
        if let Some(a) = tr.action {
            let verb = match a.verb {
                Verb::Enable => "enable",
                Verb::Disable => "disable",
                Verb::Execute => "execute",
            };
            extra.push(format!("{verb} {}", self.tasks[a.task.index()].primitive));
        }
        if !extra.is_empty() {
            s.push_str(&format!(" [{}]", extra.join(", ")));
        }
        s
    }

    /// Checks structural well-formedness: ids in range, no transition without inputs,
    /// no duplicate place in a preset or postset.
    pub fn validate(&self) -> Result<(), NetError> {
        let np = self.places.len() as u32;
        for (i, o) in self.origins.iter().enumerate() {
            if let Some(p) = o.parent
                && p.index() >= self.origins.len()
            {
                return Err(NetError::BadId(format!("origin {i} has parent {}", p.0)));
            }
        }
        for (i, p) in self.places.iter().enumerate() {
            if p.origin.index() >= self.origins.len() {
                return Err(NetError::BadId(format!(
                    "place {i} has origin {}",
                    p.origin.0
                )));
            }
        }
        let mut seen = vec![u32::MAX; self.places.len()];
        let mut stamp = 0u32;
        for (t, tr) in self.transitions() {
            if tr.origin.index() >= self.origins.len() {
                return Err(NetError::BadId(format!(
                    "transition {} has origin {}",
                    t.0, tr.origin.0
                )));
            }
            if tr.pre.0 > tr.pre.1
                || tr.pre.1 as usize > self.pre_arcs.len()
                || tr.post.0 > tr.post.1
                || tr.post.1 as usize > self.post_arcs.len()
            {
                return Err(NetError::BadId(format!(
                    "transition {} has arcs out of range",
                    t.0
                )));
            }
            let pre = self.pre(t);
            let post = self.post(t);
            if pre.is_empty() {
                return Err(NetError::NoInput(t));
            }
            for set in [pre, post] {
                for p in set {
                    if p.0 >= np {
                        return Err(NetError::BadId(format!(
                            "transition {} has arc to place {}",
                            t.0, p.0
                        )));
                    }
                    // A stamp per place keeps the duplicate check linear in the arcs.
                    if seen[p.index()] == stamp {
                        return Err(NetError::DuplicateArc(t, *p));
                    }
                    seen[p.index()] = stamp;
                }
                stamp += 1;
            }
            for a in [tr.trigger_task(), tr.action.map(|a| a.task)]
                .into_iter()
                .flatten()
            {
                if a.index() >= self.tasks.len() {
                    return Err(NetError::BadId(format!(
                        "transition {} refers to task {}",
                        t.0, a.0
                    )));
                }
            }
        }
        for p in &self.rest {
            if p.0 >= np {
                return Err(NetError::BadId(format!("rest marking has place {}", p.0)));
            }
        }
        for (o, i) in &self.interfaces {
            if o.index() >= self.origins.len() || i.places().iter().any(|p| p.0 >= np) {
                return Err(NetError::BadId("interface out of range".into()));
            }
        }
        Ok(())
    }
}

impl Transition {
    fn trigger_task(&self) -> Option<TaskId> {
        match self.trigger {
            Trigger::Event { task, .. } => Some(task),
            Trigger::Internal => None,
        }
    }
}

/// A structural defect of a net.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NetError {
    /// An id points outside its table.
    #[error("id out of range: {0}")]
    BadId(String),
    /// A transition without input places would be enabled forever (unbounded).
    #[error("transition {} has no input place, so it is always enabled and the net is unbounded", .0.0)]
    NoInput(TransitionId),
    /// The same place appears twice in a preset or postset (arc weights are 1).
    #[error("transition {} has two arcs to place {} (arc weights are 1)", .0.0, .1.0)]
    DuplicateArc(TransitionId, PlaceId),
}

/// Values grouped by place, as compressed rows: those of place `p` are
/// `list[off[p]..off[p + 1]]`, in the order `pairs` yields them. `pairs` gives
/// `(place, value)` and is called twice, to count and to fill.
pub(crate) fn by_place<I>(places: usize, pairs: impl Fn() -> I) -> (Vec<u32>, Vec<u32>)
where
    I: Iterator<Item = (usize, u32)>,
{
    let mut off = vec![0u32; places + 1];
    for (p, _) in pairs() {
        off[p + 1] += 1;
    }
    for p in 0..places {
        off[p + 1] += off[p];
    }
    let mut fill = off.clone();
    let mut list = vec![0u32; off[places] as usize];
    for (p, v) in pairs() {
        list[fill[p] as usize] = v;
        fill[p] += 1;
    }
    (off, list)
}
