//! Editing nets by hand, for tests and tools that study broken nets (feature `test-support`).
//!
//! A [`RawNet`] is any net at all: it can be given to [`crate::verify()`], the explorer and the
//! exports, but there is no way from it to a [`crate::CertifiedNet`] other than
//! [`crate::CertifiedNet::import`], which verifies it. `Net`'s own mutators are private to this
//! crate, so the net inside a certified net cannot be edited.

use std::ops::Deref;

use crate::net::{
    Interface, LocalName, Net, Origin, OriginId, PlaceId, Task, TransitionId, Trigger,
};
use mission::{Action, TaskId};

/// A net under construction or surgery.
#[derive(Clone, Debug, Default)]
pub struct RawNet(Net);

impl RawNet {
    /// An empty net.
    pub fn new() -> Self {
        Self::default()
    }
    /// The net, to hand to a verifier or an export.
    pub fn into_net(self) -> Net {
        self.0
    }
    /// Adds an origin.
    pub fn add_origin(&mut self, origin: Origin) -> OriginId {
        self.0.add_origin(origin)
    }
    /// Adds a place.
    pub fn add_place(&mut self, origin: OriginId, name: LocalName) -> PlaceId {
        self.0.add_place(origin, name)
    }
    /// Adds a task instance.
    pub fn add_task(&mut self, task: Task) -> TaskId {
        self.0.add_task(task)
    }
    /// Adds a transition with its arcs.
    pub fn add_transition(
        &mut self,
        origin: OriginId,
        name: LocalName,
        trigger: Trigger,
        action: Option<Action>,
        pre: &[PlaceId],
        post: &[PlaceId],
    ) -> TransitionId {
        self.0
            .add_transition(origin, name, trigger, action, pre, post)
    }
    /// Replaces the input and output places of a transition.
    pub fn replace_arcs(&mut self, t: TransitionId, pre: &[PlaceId], post: &[PlaceId]) {
        self.0.replace_arcs(t, pre, post)
    }
    /// Marks a place in the rest marking.
    pub fn add_rest_token(&mut self, p: PlaceId) {
        self.0.add_rest_token(p)
    }
    /// Records the interface of a task or structure.
    pub fn record_interface(&mut self, origin: OriginId, iface: Interface) {
        self.0.record_interface(origin, iface)
    }
    /// Sets the parent of an origin.
    pub fn set_parent(&mut self, child: OriginId, parent: OriginId) {
        self.0.set_parent(child, parent)
    }
}

impl From<Net> for RawNet {
    /// A copy of a net to edit (`certified.net().clone().into()`); the certified one is
    /// untouched.
    fn from(net: Net) -> Self {
        Self(net)
    }
}

impl Deref for RawNet {
    type Target = Net;
    fn deref(&self) -> &Net {
        &self.0
    }
}
