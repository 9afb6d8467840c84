//! The arm's primitives, one unit per file, and their list: the dispatch
//! ([`ArmPrimitive`]) and the catalog entries ([`PRIMITIVES`](crate::PRIMITIVES)) both come
//! from it.

mod force_above;
mod grasp;
mod lost_target_contact;
mod manipulator;
mod reach_target;
mod reshape_hand;
mod take_object;

pub use reshape_hand::hand_characterization;

use crate::context::Cx;

aal::primitives! {
    /// A running arm primitive (`Manipulator`, a command, runs at once and is not kept).
    pub(crate) enum ArmPrimitive for Cx<'_> {
        Manipulator(manipulator::Manipulator),
        ReshapeHand(reshape_hand::ReshapeHand),
        ReachTarget(reach_target::ReachTarget),
        Grasp(grasp::Grasp),
        TakeObject(take_object::TakeObject),
        LostTargetContact(lost_target_contact::LostTargetContact),
        ForceAbove(force_above::ForceAbove),
    }
}
