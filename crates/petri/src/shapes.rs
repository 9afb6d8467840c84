//! Reference shapes of composed nets, shared by benchmarks, examples and tests.

use crate::builder::{BuildError, NetBuilder, Source, TaskNet};
use crate::certificate::CertifiedNet;
use crate::template::PrimitiveKind;
use mission::Arg;

/// `parallel {A1; A2; ...; Ak} and ... and {...}`: `branches` branches of `per_branch`
/// action tasks in sequence (the explorer benchmark's shape).
pub fn parallel_and_of_sequences(
    branches: usize,
    per_branch: usize,
) -> Result<CertifiedNet, BuildError> {
    let act = PrimitiveKind::Action
        .certified()
        .map_err(|e| BuildError::Uncertified(e.to_string()))?;
    let mut b = NetBuilder::new();
    let mut kids = Vec::with_capacity(branches);
    for k in 0..branches {
        let tasks = (0..per_branch)
            .map(|j| {
                b.task(
                    act,
                    "Goto",
                    vec![],
                    Source::label(format!("Goto{}_{}", k + 1, j + 1)),
                )
            })
            .collect();
        kids.push(b.sequence(Source::label("sequence"), tasks)?);
    }
    let root = b.parallel_and(Source::label("parallel-and"), kids)?;
    b.finish(root)
}

/// A generated mission of about `tasks` primitive tasks: a sequence of blocks, each of 13
/// tasks using every operator, like Fig. 5 of the paper:
/// `try { Vehicle(ON); parallel {KeepAltitude} or {Goto; Lights(ON); SearchObject};
/// while (HeartBeat) {Mode(USBL)}; if (LowBattery) {Goto} else {Surface} }
/// catch { parallel {Timeout} or {WaterLeakage} } do { AbortMission }`.
pub fn generated_mission(tasks: usize) -> Result<CertifiedNet, BuildError> {
    let k = |kind: PrimitiveKind| {
        kind.certified()
            .map_err(|e| BuildError::Uncertified(e.to_string()))
    };
    let (cmd, beh, act, cond, timer) = (
        k(PrimitiveKind::Command)?,
        k(PrimitiveKind::Behaviour)?,
        k(PrimitiveKind::Action)?,
        k(PrimitiveKind::Condition)?,
        k(PrimitiveKind::Timer)?,
    );
    let blocks = tasks.div_ceil(13).max(1);
    let mut b = NetBuilder::with_capacity(blocks * 13);
    let l = Source::label;
    let mut seq: Vec<TaskNet> = Vec::with_capacity(blocks);
    for _ in 0..blocks {
        let on = b.task(
            cmd,
            "Vehicle",
            vec![Arg::Symbol("ON".into())],
            l("Vehicle(ON)"),
        );
        let keep = b.task(
            beh,
            "KeepAltitude",
            vec![Arg::Number(2.0)],
            l("KeepAltitude(2)"),
        );
        let go = b.task(
            act,
            "Goto",
            vec![Arg::Number(1.0), Arg::Number(2.0)],
            l("Goto(1, 2)"),
        );
        let lights = b.task(
            cmd,
            "Lights",
            vec![Arg::Symbol("ON".into())],
            l("Lights(ON)"),
        );
        let search = b.task(act, "SearchObject", vec![], l("SearchObject()"));
        let s = b.sequence(l("sequence"), vec![go, lights, search])?;
        let por = b.parallel_or(l("parallel-or"), vec![keep, s])?;
        let hb = b.task(cond, "HeartBeat", vec![Arg::Number(5.0)], l("HeartBeat(5)"));
        let mode = b.task(
            cmd,
            "Mode",
            vec![Arg::Symbol("USBL".into())],
            l("Mode(USBL)"),
        );
        let w = b.while_do(l("while"), hb, mode)?;
        let low = b.task(
            cond,
            "LowBattery",
            vec![Arg::Number(20.0)],
            l("LowBattery(20)"),
        );
        let go2 = b.task(
            act,
            "Goto",
            vec![Arg::Number(0.0), Arg::Number(0.0)],
            l("Goto(0, 0)"),
        );
        let surf = b.task(act, "Surface", vec![], l("Surface()"));
        let ite = b.if_then_else(l("if"), low, go2, Some(surf))?;
        let body = b.sequence(l("sequence"), vec![on, por, w, ite])?;
        let t = b.task(
            timer,
            "Timeout",
            vec![Arg::Number(600.0)],
            l("Timeout(600)"),
        );
        let leak = b.task(cond, "WaterLeakage", vec![], l("WaterLeakage()"));
        let alarms = b.parallel_or(l("parallel-or"), vec![t, leak])?;
        let abort = b.task(act, "AbortMission", vec![], l("AbortMission()"));
        seq.push(b.try_catch_do(l("try"), body, alarms, abort)?);
    }
    let root = b.sequence(l("mission"), seq)?;
    b.finish(root)
}
