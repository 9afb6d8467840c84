//! Outcome analysis: for each block, which primitive outcomes can end it ok or with a
//! failure. For every `while` this says which outcomes run its body again and which leave
//! it, the kind of flaw the classic net properties cannot see (Fig. 5's grasp loop, as
//! printed, goes round again when `TakeObject()` succeeds).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

use petri::{PrimitiveKind, Span};
use serde::Serialize;

use crate::ast::{Block, Call, Mission, Stmt};
use crate::catalog::{Catalog, Kind};
use crate::diag::Diagnostic;

/// What made a block end: a primitive's outcome, or the moment the enclosing structure began
/// it (for instantaneous tasks: commands and constants end when they start).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct Cause {
    /// Byte offset of the task (orders causes as in the source).
    pub at: u32,
    /// The task as written, e.g. `TakeObject()`; or a description of the start.
    pub task: String,
    /// `ok`, `fail`, `expired`, or `start` for the start of the structure.
    pub outcome: &'static str,
    /// The primitive's kind (`action`, `condition`, ...), empty for a start.
    pub kind: String,
}

impl fmt::Display for Cause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.outcome {
            "ok" => write!(f, "{} ends ok", self.task),
            "fail" => write!(f, "{} fails", self.task),
            "expired" => write!(f, "{} expires", self.task),
            _ => f.write_str(&self.task),
        }
    }
}

type Causes = BTreeSet<Cause>;

/// What leaves a `while` and what runs its body again.
#[derive(Clone, Debug, Serialize)]
pub struct LoopReport {
    /// The loop's span.
    #[serde(skip)]
    pub span: Span,
    /// 1-based line and column of `while`.
    pub line: usize,
    /// Column.
    pub column: usize,
    /// Outcomes after which the body runs (the condition ended ok).
    pub runs_body: Vec<Cause>,
    /// Outcomes that end the loop ok (the condition failed).
    pub ends_ok: Vec<Cause>,
    /// Outcomes that end the loop with a failure (the body failed).
    pub ends_fail: Vec<Cause>,
}

impl fmt::Display for LoopReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let list = |v: &[Cause]| {
            if v.is_empty() {
                "never".to_string()
            } else {
                v.iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join("; ")
            }
        };
        writeln!(f, "while at {}:{}", self.line, self.column)?;
        writeln!(f, "  runs its body when: {}", list(&self.runs_body))?;
        writeln!(f, "  ends ok when: {}", list(&self.ends_ok))?;
        writeln!(f, "  ends with a failure when: {}", list(&self.ends_fail))
    }
}

struct Analyser<'a> {
    lines: crate::diag::LineIndex,
    catalog: &'a Catalog,
    loops: BTreeMap<u32, LoopReport>,
    lints: BTreeMap<u32, Diagnostic>,
}

/// Analyses every loop of a mission; returns the reports and lint warnings.
pub fn analyse_loops(mission: &Mission, catalog: &Catalog) -> (Vec<LoopReport>, Vec<Diagnostic>) {
    analyse_loops_in(mission, catalog, "")
}

/// Same, with the source for line numbers.
pub fn analyse_loops_in(
    mission: &Mission,
    catalog: &Catalog,
    src: &str,
) -> (Vec<LoopReport>, Vec<Diagnostic>) {
    let mut a = Analyser {
        lines: crate::diag::LineIndex::new(src),
        catalog,
        loops: BTreeMap::new(),
        lints: BTreeMap::new(),
    };
    let start: Causes = [Cause {
        at: mission.span.start,
        task: "the mission starts".into(),
        outcome: "start",
        kind: String::new(),
    }]
    .into();
    a.block(&mission.body, &start);
    (
        a.loops.into_values().collect(),
        a.lints.into_values().collect(),
    )
}

fn union(a: &Causes, b: &Causes) -> Causes {
    a.union(b).cloned().collect()
}

impl Analyser<'_> {
    fn block(&mut self, b: &Block, start: &Causes) -> (Causes, Causes) {
        let mut cur = start.clone();
        let mut fail = Causes::new();
        for s in &b.stmts {
            let (o, f) = self.stmt(s, &cur);
            fail.extend(f);
            cur = o;
        }
        (cur, fail)
    }

    fn call(&mut self, c: &Call, start: &Causes) -> (Causes, Causes) {
        let Some(p) = self.catalog.get(&c.name) else {
            return (Causes::new(), Causes::new());
        };
        let ev = |outcome: &'static str, kind: &str| -> Causes {
            [Cause {
                at: c.span.start,
                task: c.to_string(),
                outcome,
                kind: kind.to_string(),
            }]
            .into()
        };
        let kind = p.kind.name();
        match &p.kind {
            Kind::Builtin(PrimitiveKind::Action | PrimitiveKind::Condition) | Kind::Custom(_) => {
                (ev("ok", &kind), ev("fail", &kind))
            }
            Kind::Builtin(PrimitiveKind::Behaviour) => (Causes::new(), ev("fail", &kind)),
            Kind::Builtin(PrimitiveKind::Timer) => (ev("expired", &kind), Causes::new()),
            Kind::Builtin(PrimitiveKind::Command | PrimitiveKind::ConstantOk) => {
                (start.clone(), Causes::new())
            }
            Kind::Builtin(PrimitiveKind::ConstantFail) => (Causes::new(), start.clone()),
        }
    }

    fn stmt(&mut self, s: &Stmt, start: &Causes) -> (Causes, Causes) {
        match s {
            Stmt::Call(c) => self.call(c, start),
            Stmt::Try {
                body,
                catch,
                handler,
                ..
            } => {
                let (to, tf) = self.block(body, start);
                let (co, cf) = self.block(catch, start);
                let (d_o, d_f) = self.block(handler, &union(&co, &cf));
                (union(&to, &d_o), union(&tf, &d_f))
            }
            Stmt::Parallel { branches, .. } => {
                let mut ok = Causes::new();
                let mut fail = Causes::new();
                for b in branches {
                    let (o, f) = self.block(b, start);
                    ok.extend(o);
                    fail.extend(f);
                }
                (ok, fail)
            }
            Stmt::If {
                cond, then, els, ..
            } => {
                let (co, cf) = self.block(cond, start);
                let (to, tf) = self.block(then, &co);
                let (eo, ef) = match els {
                    Some(e) => self.block(e, &cf),
                    None => (cf, Causes::new()),
                };
                (union(&to, &eo), union(&tf, &ef))
            }
            Stmt::While { cond, body, span } => {
                let entry: Causes = [Cause {
                    at: span.start,
                    task: "the loop is entered".into(),
                    outcome: "start",
                    kind: String::new(),
                }]
                .into();
                let mut body_ok = Causes::new();
                // Fixpoint: the condition also starts after the body ends ok.
                let (co, cf, bf) = loop {
                    let cond_start = union(&entry, &body_ok);
                    let (co, cf) = self.block(cond, &cond_start);
                    let (bo, bf) = self.block(body, &co);
                    if bo == body_ok {
                        break (co, cf, bf);
                    }
                    body_ok = bo;
                };
                let (line, column) = self.lines.line_col(span.start);
                let inside = |c: &Cause| c.at >= cond.span.start && c.at < cond.span.end;
                let successes: Vec<&Cause> = co
                    .iter()
                    .filter(|c| inside(c) && c.outcome == "ok" && c.kind == "action")
                    .collect();
                if let Some(first) = successes.first() {
                    let leaves: Vec<String> = cf.iter().map(|c| c.to_string()).collect();
                    let d = Diagnostic::warning(
                        "W0301",
                        format!("when `{}` succeeds, this loop runs its body again", first.task),
                        *span,
                        format!("the condition ends ok when {first}, and an ok condition runs the body"),
                    )
                    .with_help(if leaves.is_empty() {
                        "this loop never ends ok; invert the condition (`if (X) { False() } else { True() }`) where its success should leave the loop".to_string()
                    } else {
                        format!("the loop only ends ok when: {}; if a success should leave the loop, invert it (`if (X) {{ False() }} else {{ True() }}`)", leaves.join("; "))
                    });
                    self.lints.insert(span.start, d);
                }
                self.loops.insert(
                    span.start,
                    LoopReport {
                        span: *span,
                        line,
                        column,
                        runs_body: co.iter().cloned().collect(),
                        ends_ok: cf.iter().cloned().collect(),
                        ends_fail: bf.iter().cloned().collect(),
                    },
                );
                // Seen from outside, "the loop is entered" is whatever began the loop.
                let from_outside = |set: &Causes| -> Causes {
                    let mut out: Causes =
                        set.iter().filter(|c| !entry.contains(c)).cloned().collect();
                    if set.iter().any(|c| entry.contains(c)) {
                        out.extend(start.iter().cloned());
                    }
                    out
                };
                (from_outside(&cf), from_outside(&bf))
            }
        }
    }
}
