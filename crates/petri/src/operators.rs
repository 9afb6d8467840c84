//! The operators as objects of proof: each operator's glue (the code of [`NetBuilder`])
//! composed with abstract child blocks and verified exhaustively, aborts racing completions
//! included.

use serde::Serialize;

use crate::builder::{BuildError, NetBuilder, Source, TaskNet};
use crate::certificate::CertifiedNet;
use crate::template::{CertifiedTemplate, abstract_child};
use crate::verify::{Report, VerifyOptions, verify};

/// The compounding operators.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Operator {
    /// `A; B; ...`
    Sequence,
    /// `try {T} catch {C} do {D}`
    TryCatchDo,
    /// `parallel {A} or {B} ...`
    ParallelOr,
    /// `parallel {A} or {B} ...` in the linear shape used above
    /// [`crate::builder::BROADCAST_MAX_BRANCHES`] branches.
    ParallelOrWide,
    /// `parallel {A} and {B} ...`
    ParallelAnd,
    /// `if (C) {T} else {E}`
    IfThenElse,
    /// `if (C) {T}`
    IfThen,
    /// `while (C) {B}`
    WhileDo,
}

impl Operator {
    /// All operators.
    pub const ALL: [Operator; 8] = [
        Operator::Sequence,
        Operator::TryCatchDo,
        Operator::ParallelOr,
        Operator::ParallelOrWide,
        Operator::ParallelAnd,
        Operator::IfThenElse,
        Operator::IfThen,
        Operator::WhileDo,
    ];

    /// The operator's name.
    pub fn name(self) -> &'static str {
        match self {
            Operator::Sequence => "sequence",
            Operator::TryCatchDo => "try-catch-do",
            Operator::ParallelOr => "parallel-or",
            Operator::ParallelOrWide => "parallel-or (wide)",
            Operator::ParallelAnd => "parallel-and",
            Operator::IfThenElse => "if-then-else",
            Operator::IfThen => "if-then",
            Operator::WhileDo => "while-do",
        }
    }

    /// The arities that are verified exhaustively (`None`: fixed arity).
    pub fn verified_arities(self) -> Vec<usize> {
        match self {
            Operator::Sequence => vec![0, 2, 3, 4],
            Operator::ParallelOr | Operator::ParallelOrWide | Operator::ParallelAnd => {
                vec![0, 1, 2, 3, 4]
            }
            Operator::TryCatchDo | Operator::IfThenElse => vec![3],
            Operator::IfThen | Operator::WhileDo => vec![2],
        }
    }

    /// Applies the operator to `children` in `b`.
    pub fn apply(
        self,
        b: &mut NetBuilder,
        src: Source,
        children: Vec<TaskNet>,
    ) -> Result<TaskNet, BuildError> {
        let fixed = match self {
            Operator::TryCatchDo | Operator::IfThenElse => Some(3),
            Operator::IfThen | Operator::WhileDo => Some(2),
            _ => None,
        };
        if let Some(expected) = fixed
            && children.len() != expected
        {
            return Err(BuildError::Arity {
                operator: self.name(),
                expected,
                got: children.len(),
            });
        }
        let mut it = children.into_iter();
        match self {
            Operator::Sequence => b.sequence(src, it.collect()),
            Operator::ParallelOr => b.parallel_or(src, it.collect()),
            Operator::ParallelOrWide => b.parallel_or_wide(src, it.collect()),
            Operator::ParallelAnd => b.parallel_and(src, it.collect()),
            // The arity was checked above, so `next` always has a block here.
            Operator::TryCatchDo => match (it.next(), it.next(), it.next()) {
                (Some(t), Some(c), Some(d)) => b.try_catch_do(src, t, c, d),
                _ => Err(BuildError::Arity {
                    operator: self.name(),
                    expected: 3,
                    got: 0,
                }),
            },
            Operator::IfThenElse => match (it.next(), it.next(), it.next()) {
                (Some(c), Some(t), Some(e)) => b.if_then_else(src, c, t, Some(e)),
                _ => Err(BuildError::Arity {
                    operator: self.name(),
                    expected: 3,
                    got: 0,
                }),
            },
            Operator::IfThen => match (it.next(), it.next()) {
                (Some(c), Some(t)) => b.if_then_else(src, c, t, None),
                _ => Err(BuildError::Arity {
                    operator: self.name(),
                    expected: 2,
                    got: 0,
                }),
            },
            Operator::WhileDo => match (it.next(), it.next()) {
                (Some(c), Some(body)) => b.while_do(src, c, body),
                _ => Err(BuildError::Arity {
                    operator: self.name(),
                    expected: 2,
                    got: 0,
                }),
            },
        }
    }
}

/// The operator applied to `n` abstract children (fixed-arity operators ignore `n`).
pub fn with_abstract_children(
    op: Operator,
    n: usize,
    child: &CertifiedTemplate,
) -> Result<CertifiedNet, BuildError> {
    let n = match op {
        Operator::TryCatchDo | Operator::IfThenElse => 3,
        Operator::IfThen | Operator::WhileDo => 2,
        _ => n,
    };
    let mut b = NetBuilder::new();
    let children: Vec<TaskNet> = (1..=n)
        .map(|k| b.task(child, "Child", vec![], Source::label(format!("child{k}"))))
        .collect();
    let root = op.apply(&mut b, Source::label(op.name()), children)?;
    b.finish(root)
}

/// Verifies one operator at one arity over abstract children.
pub fn verify_operator(op: Operator, n: usize) -> Result<Report, String> {
    let child = abstract_child().certify().map_err(|e| e.to_string())?;
    let net = with_abstract_children(op, n, &child).map_err(|e| e.to_string())?;
    Ok(verify(
        net.net(),
        &net.interface(),
        &VerifyOptions::default(),
    ))
}
