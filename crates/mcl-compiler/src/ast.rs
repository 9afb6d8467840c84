//! The MCL syntax tree, with source spans, and its canonical pretty-printer.

use std::fmt::{self, Write as _};

use petri::Span;

/// A whole mission: `mission { ... }`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mission {
    /// The mission body.
    pub body: Block,
    /// The whole `mission { ... }`.
    pub span: Span,
}

/// A `{ ... }` block or a `( ... )` condition: statements run in sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    /// The statements.
    pub stmts: Vec<Stmt>,
    /// From the opening to the closing delimiter.
    pub span: Span,
}

/// Which parallel structure.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ParKind {
    /// `parallel {A} or {B}`: the first to end wins.
    Or,
    /// `parallel {A} and {B}`: all must end ok.
    And,
}

/// A statement.
#[derive(Clone, Debug, PartialEq)]
pub enum Stmt {
    /// A task: `Name(args)`.
    Call(Call),
    /// `try {T} catch {C} do {D}`.
    Try {
        /// The try block.
        body: Block,
        /// The catch block.
        catch: Block,
        /// The do block.
        handler: Block,
        /// The whole structure.
        span: Span,
    },
    /// `parallel {A} or {B} ...` or `parallel {A} and {B} ...`.
    Parallel {
        /// `or` or `and`.
        kind: ParKind,
        /// The branches (at least one).
        branches: Vec<Block>,
        /// The whole structure.
        span: Span,
    },
    /// `if (C) {T} [else {E}]`.
    If {
        /// The condition.
        cond: Block,
        /// The then block.
        then: Block,
        /// The else block.
        els: Option<Block>,
        /// The whole structure.
        span: Span,
    },
    /// `while (C) {B}`.
    While {
        /// The condition.
        cond: Block,
        /// The body.
        body: Block,
        /// The whole structure.
        span: Span,
    },
}

impl Stmt {
    /// The statement's span.
    pub fn span(&self) -> Span {
        match self {
            Stmt::Call(c) => c.span,
            Stmt::Try { span, .. }
            | Stmt::Parallel { span, .. }
            | Stmt::If { span, .. }
            | Stmt::While { span, .. } => *span,
        }
    }
}

/// A task call.
#[derive(Clone, Debug, PartialEq)]
pub struct Call {
    /// The primitive's name.
    pub name: String,
    /// Where the name is.
    pub name_span: Span,
    /// The arguments.
    pub args: Vec<ArgExpr>,
    /// The whole call.
    pub span: Span,
}

/// An argument as written.
#[derive(Clone, Debug, PartialEq)]
pub enum ArgExpr {
    /// A number.
    Number(f64, Span),
    /// An identifier: a symbol (`ON`) or a template parameter (`OBJECT_X`).
    Ident(String, Span),
    /// A string.
    Str(String, Span),
}

impl ArgExpr {
    /// Where it is.
    pub fn span(&self) -> Span {
        match self {
            ArgExpr::Number(_, s) | ArgExpr::Ident(_, s) | ArgExpr::Str(_, s) => *s,
        }
    }
}

const NO_SPAN: Span = Span { start: 0, end: 0 };

impl Mission {
    /// The same tree with every span zeroed (to compare trees parsed from different text).
    pub fn without_spans(&self) -> Mission {
        Mission {
            body: self.body.without_spans(),
            span: NO_SPAN,
        }
    }
}

impl Block {
    fn without_spans(&self) -> Block {
        Block {
            stmts: self.stmts.iter().map(Stmt::without_spans).collect(),
            span: NO_SPAN,
        }
    }
}

impl Stmt {
    fn without_spans(&self) -> Stmt {
        match self {
            Stmt::Call(c) => Stmt::Call(Call {
                name: c.name.clone(),
                name_span: NO_SPAN,
                args: c
                    .args
                    .iter()
                    .map(|a| match a {
                        ArgExpr::Number(x, _) => ArgExpr::Number(*x, NO_SPAN),
                        ArgExpr::Ident(s, _) => ArgExpr::Ident(s.clone(), NO_SPAN),
                        ArgExpr::Str(s, _) => ArgExpr::Str(s.clone(), NO_SPAN),
                    })
                    .collect(),
                span: NO_SPAN,
            }),
            Stmt::Try {
                body,
                catch,
                handler,
                ..
            } => Stmt::Try {
                body: body.without_spans(),
                catch: catch.without_spans(),
                handler: handler.without_spans(),
                span: NO_SPAN,
            },
            Stmt::Parallel { kind, branches, .. } => Stmt::Parallel {
                kind: *kind,
                branches: branches.iter().map(Block::without_spans).collect(),
                span: NO_SPAN,
            },
            Stmt::If {
                cond, then, els, ..
            } => Stmt::If {
                cond: cond.without_spans(),
                then: then.without_spans(),
                els: els.as_ref().map(Block::without_spans),
                span: NO_SPAN,
            },
            Stmt::While { cond, body, .. } => Stmt::While {
                cond: cond.without_spans(),
                body: body.without_spans(),
                span: NO_SPAN,
            },
        }
    }
}

// ---- pretty-printer ------------------------------------------------------------------

fn ind(out: &mut String, depth: usize) {
    for _ in 0..depth {
        out.push_str("  ");
    }
}

fn print_stmts(out: &mut String, stmts: &[Stmt], depth: usize) {
    for (k, s) in stmts.iter().enumerate() {
        ind(out, depth);
        print_stmt(out, s, depth);
        if k + 1 < stmts.len() && matches!(s, Stmt::Call(_)) {
            out.push(';');
        }
        out.push('\n');
    }
}

fn print_block(out: &mut String, b: &Block, depth: usize) {
    out.push_str("{\n");
    print_stmts(out, &b.stmts, depth + 1);
    ind(out, depth);
    out.push('}');
}

fn print_cond(out: &mut String, b: &Block, depth: usize) {
    if b.stmts.len() == 1
        && let Stmt::Call(c) = &b.stmts[0]
    {
        let _ = write!(out, "({c})");
        return;
    }
    out.push_str("(\n");
    print_stmts(out, &b.stmts, depth + 1);
    ind(out, depth);
    out.push(')');
}

fn print_stmt(out: &mut String, s: &Stmt, depth: usize) {
    match s {
        Stmt::Call(c) => {
            let _ = write!(out, "{c}");
        }
        Stmt::Try {
            body,
            catch,
            handler,
            ..
        } => {
            out.push_str("try ");
            print_block(out, body, depth);
            out.push_str(" catch ");
            print_block(out, catch, depth);
            out.push_str(" do ");
            print_block(out, handler, depth);
        }
        Stmt::Parallel { kind, branches, .. } => {
            out.push_str("parallel ");
            for (k, b) in branches.iter().enumerate() {
                if k > 0 {
                    out.push_str(match kind {
                        ParKind::Or => " or ",
                        ParKind::And => " and ",
                    });
                }
                print_block(out, b, depth);
            }
        }
        Stmt::If {
            cond, then, els, ..
        } => {
            out.push_str("if ");
            print_cond(out, cond, depth);
            out.push(' ');
            print_block(out, then, depth);
            if let Some(e) = els {
                out.push_str(" else ");
                print_block(out, e, depth);
            }
        }
        Stmt::While { cond, body, .. } => {
            out.push_str("while ");
            print_cond(out, cond, depth);
            out.push(' ');
            print_block(out, body, depth);
        }
    }
}

impl fmt::Display for Call {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}(", self.name)?;
        for (k, a) in self.args.iter().enumerate() {
            if k > 0 {
                f.write_str(", ")?;
            }
            match a {
                ArgExpr::Number(x, _) => write!(f, "{x}")?,
                ArgExpr::Ident(s, _) => f.write_str(s)?,
                ArgExpr::Str(s, _) => write!(f, "{}", quote(s))?,
            }
        }
        f.write_str(")")
    }
}

fn quote(s: &str) -> String {
    let mut q = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            '\t' => q.push_str("\\t"),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

impl fmt::Display for Mission {
    /// The canonical form: two-space indentation, `;` only between tasks.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut out = String::from("mission ");
        print_block(&mut out, &self.body, 0);
        out.push('\n');
        f.write_str(&out)
    }
}
