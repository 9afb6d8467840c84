//! The MCL parser: recursive descent over tokens, never giving up at the first error. It
//! returns the tree it could build plus diagnostics; after an error it skips to the next `;`
//! or to the `}` that closes the current block.
//!
//! Grammar (EBNF; see `docs/mcl.md`):
//! ```text
//! mission  = "mission" block ;
//! block    = "{" stmts "}" ;
//! cond     = "(" stmts ")" ;
//! stmts    = [ stmt { [";"] stmt } [";"] ] ;     (* ";" required after a call *)
//! stmt     = call | try | parallel | if | while ;
//! call     = IDENT "(" [ arg { "," arg } ] ")" ;
//! arg      = NUMBER | IDENT | STRING ;
//! try      = "try" block "catch" block "do" block ;
//! parallel = "parallel" block { "or" block } | "parallel" block "and" block { "and" block } ;
//! if       = "if" cond block [ "else" block ] ;
//! while    = "while" cond block ;
//! ```

use petri::Span;

use crate::ast::{ArgExpr, Block, Call, Mission, ParKind, Stmt};
use crate::diag::{Diagnostic, line_col};
use crate::lexer::{Kw, Tok, Token, lex};

/// What the parser produced: a tree (if the input had a `mission`) and diagnostics.
#[derive(Debug, Clone)]
pub struct Parsed {
    /// The mission, as far as it could be built.
    pub mission: Option<Mission>,
    /// Errors and warnings, in source order.
    pub diagnostics: Vec<Diagnostic>,
}

/// Parses MCL source.
pub fn parse(src: &str) -> Parsed {
    let mut diags = Vec::new();
    let toks = lex(src, &mut diags);
    let mut p = Parser {
        src,
        toks,
        pos: 0,
        diags,
        brace_hint_given: false,
        depth: 0,
    };
    let mission = p.mission();
    let mut diagnostics = p.diags;
    diagnostics.sort_by_key(|d| d.primary.0.start);
    Parsed {
        mission,
        diagnostics,
    }
}

struct Parser<'s> {
    src: &'s str,
    toks: Vec<Token>,
    pos: usize,
    diags: Vec<Diagnostic>,
    /// A misplaced-brace diagnostic was given: errors it causes further on are not reported.
    brace_hint_given: bool,
    depth: usize,
}

/// Nesting bound: deeper input is refused instead of overflowing the stack.
const MAX_DEPTH: usize = 200;

type PResult<T> = Result<T, ()>;

fn join(a: Span, b: Span) -> Span {
    Span {
        start: a.start.min(b.start),
        end: a.end.max(b.end),
    }
}

impl<'s> Parser<'s> {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].tok
    }
    fn span(&self) -> Span {
        self.toks[self.pos].span
    }
    fn prev_span(&self) -> Span {
        self.toks[self.pos.saturating_sub(1)].span
    }
    fn bump(&mut self) -> Token {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }
    fn at(&self, t: &Tok) -> bool {
        self.peek() == t
    }
    fn line(&self, s: Span) -> usize {
        // Only used while reporting an error, so a scan is fine.
        line_col(self.src, s.start).0
    }

    fn err_expected(&mut self, what: &str, help: Option<&str>) {
        let found = self.peek().describe();
        let mut d = Diagnostic::error(
            "E0100",
            format!("expected {what}, found {found}"),
            self.span(),
            format!("expected {what}"),
        );
        if let Some(h) = help {
            d = d.with_help(h);
        }
        self.diags.push(d);
    }

    fn expect(&mut self, t: Tok, what: &str) -> PResult<Span> {
        if self.at(&t) {
            Ok(self.bump().span)
        } else {
            self.err_expected(what, None);
            Err(())
        }
    }

    fn mission(&mut self) -> Option<Mission> {
        if !self.at(&Tok::Kw(Kw::Mission)) {
            self.err_expected(
                "`mission`",
                Some("a mission file starts with `mission { ... }`"),
            );
            return None;
        }
        let start = self.bump().span;
        let body = self.block().ok()?;
        let span = join(start, body.span);
        if !self.at(&Tok::Eof) && !self.brace_hint_given {
            let found = self.peek().describe();
            let d = Diagnostic::error("E0101", format!("expected the end of the file after the mission, found {found}"), self.span(), "nothing may follow the mission")
                .with_label(body.span, "the mission ends here")
                .with_help("put everything inside `mission { ... }`; if this was meant to be part of the mission, a `}` before it closes the mission too early");
            self.diags.push(d);
        }
        Some(Mission { body, span })
    }

    fn block(&mut self) -> PResult<Block> {
        let open = self.expect(Tok::LBrace, "`{`")?;
        self.block_rest(open, Tok::RBrace)
    }

    fn cond(&mut self) -> PResult<Block> {
        let open = self.expect(Tok::LParen, "`(` before the condition")?;
        self.block_rest(open, Tok::RParen)
    }

    /// Statements up to the closing delimiter `close`.
    fn block_rest(&mut self, open: Span, close: Tok) -> PResult<Block> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            self.diags.push(Diagnostic::error(
                "E0109",
                format!("blocks nested deeper than {MAX_DEPTH} levels"),
                open,
                "too deep",
            ));
            self.depth -= 1;
            return Err(());
        }
        let mut stmts = Vec::new();
        loop {
            if self.at(&close) {
                let end = self.bump().span;
                self.depth -= 1;
                return Ok(Block {
                    stmts,
                    span: join(open, end),
                });
            }
            if self.at(&Tok::Eof) {
                if !self.brace_hint_given {
                    let what = if close == Tok::RBrace { "`}`" } else { "`)`" };
                    let d = Diagnostic::error(
                        "E0102",
                        format!("expected {what}, found the end of the file"),
                        self.span(),
                        format!("expected {what}"),
                    )
                    .with_label(open, "this block is never closed");
                    self.diags.push(d);
                }
                self.depth -= 1;
                return Err(());
            }
            if self.at(&Tok::Semi) {
                // An empty statement (`;;` or `{ ; }`) is accepted.
                self.bump();
                continue;
            }
            match self.stmt() {
                Ok(s) => {
                    let ends_with_brace = !matches!(s, Stmt::Call(_));
                    stmts.push(s);
                    if self.at(&Tok::Semi) {
                        self.bump();
                    } else if !self.at(&close) && !ends_with_brace && !self.at(&Tok::Eof) {
                        let found = self.peek().describe();
                        let prev = self.prev_span();
                        self.diags.push(
                            Diagnostic::error("E0103", format!("expected `;` between statements, found {found}"), self.span(), "expected `;` before this")
                                .with_label(prev, "after this task")
                                .with_help("separate tasks with `;` (a structure that ends with `}` needs none)"),
                        );
                    }
                }
                Err(()) => self.recover(&close),
            }
        }
    }

    /// Skips to just after the next `;`, or to the closing delimiter of the current block,
    /// stepping over balanced braces and parentheses.
    fn recover(&mut self, close: &Tok) {
        let mut depth = 0i32;
        loop {
            match self.peek() {
                Tok::Eof => return,
                Tok::LBrace | Tok::LParen => depth += 1,
                Tok::RBrace | Tok::RParen => {
                    if depth == 0 {
                        if self.peek() == close {
                            return;
                        }
                    } else {
                        depth -= 1;
                    }
                }
                Tok::Semi if depth == 0 => {
                    self.bump();
                    return;
                }
                _ => {}
            }
            self.bump();
        }
    }

    fn stmt(&mut self) -> PResult<Stmt> {
        match self.peek().clone() {
            Tok::Ident(_) => self.call().map(Stmt::Call),
            Tok::Kw(Kw::Try) => self.try_stmt(),
            Tok::Kw(Kw::Parallel) => self.parallel(),
            Tok::Kw(Kw::If) => self.if_stmt(),
            Tok::Kw(Kw::While) => self.while_stmt(),
            Tok::Kw(k @ (Kw::Or | Kw::And)) => {
                let d = Diagnostic::error(
                    "E0104",
                    format!("`{}` without a `parallel` before it", k.as_str()),
                    self.span(),
                    "this does not continue a `parallel`",
                )
                .with_help(format!(
                    "`{}` joins branches: `parallel {{ A }} {} {{ B }}`",
                    k.as_str(),
                    k.as_str()
                ));
                self.diags.push(d);
                Err(())
            }
            Tok::Kw(k @ (Kw::Catch | Kw::Do | Kw::Else)) => {
                let d = Diagnostic::error(
                    "E0105",
                    format!("`{}` without the structure it belongs to", k.as_str()),
                    self.span(),
                    "unexpected here",
                )
                .with_help(match k {
                    Kw::Else => "`else` follows the block of an `if`: `if (C) { A } else { B }`",
                    _ => "`catch` and `do` follow a `try` block: `try { A } catch { B } do { C }`",
                });
                self.diags.push(d);
                Err(())
            }
            _ => {
                self.err_expected(
                    "a task or a structure",
                    Some("a statement is a task `Name(args)` or `try`, `parallel`, `if`, `while`"),
                );
                Err(())
            }
        }
    }

    fn call(&mut self) -> PResult<Call> {
        let name_tok = self.bump();
        let Tok::Ident(name) = name_tok.tok else {
            return Err(());
        };
        if !self.at(&Tok::LParen) {
            let found = self.peek().describe();
            self.diags.push(
                Diagnostic::error(
                    "E0106",
                    format!("expected `(` after `{name}`, found {found}"),
                    self.span(),
                    "expected `(`",
                )
                .with_label(name_tok.span, "a task call")
                .with_help(format!(
                    "call the task with its arguments: `{name}()` or `{name}(ARG, ...)`"
                )),
            );
            return Err(());
        }
        self.bump();
        let mut args = Vec::new();
        if !self.at(&Tok::RParen) {
            loop {
                let t = self.bump();
                args.push(match t.tok {
                    Tok::Number(x) => ArgExpr::Number(x, t.span),
                    Tok::Ident(s) => ArgExpr::Ident(s, t.span),
                    Tok::Str(s) => ArgExpr::Str(s, t.span),
                    other => {
                        self.pos -= 1;
                        let _ = other;
                        self.err_expected("an argument (a number, a name or a string)", None);
                        return Err(());
                    }
                });
                if self.at(&Tok::Comma) {
                    self.bump();
                    continue;
                }
                break;
            }
        }
        let end = self.expect(Tok::RParen, "`,` or `)` in the argument list")?;
        Ok(Call {
            name,
            name_span: name_tok.span,
            args,
            span: join(name_tok.span, end),
        })
    }

    fn try_stmt(&mut self) -> PResult<Stmt> {
        let start = self.bump().span;
        let body = self.block()?;
        if !self.at(&Tok::Kw(Kw::Catch)) {
            self.misplaced_try_close(start, &body);
            return Err(());
        }
        self.bump();
        let catch = self.block()?;
        self.expect(Tok::Kw(Kw::Do), "`do` after the `catch` block")?;
        let handler = self.block()?;
        Ok(Stmt::Try {
            span: join(start, handler.span),
            body,
            catch,
            handler,
        })
    }

    /// `try { ... parallel {A} } or {B}`: the `}` that closes `try` was meant to close only the
    /// parallel's branch (Fig. 5 of the paper as printed). Say which brace to move where.
    fn misplaced_try_close(&mut self, try_kw: Span, body: &Block) {
        let found = self.peek().clone();
        let stray = self.span();
        let close = Span {
            start: body.span.end - 1,
            end: body.span.end,
        };
        let last_parallel = body.stmts.last().and_then(|s| match s {
            Stmt::Parallel {
                kind,
                branches,
                span,
            } => Some((*kind, branches.len(), *span)),
            _ => None,
        });
        let mut d = match (&found, last_parallel) {
            (Tok::Kw(k @ (Kw::Or | Kw::And)), Some((_, _, par_span))) => {
                let kw = k.as_str();
                // The single-branch warning on that parallel is the same mistake.
                self.diags
                    .retain(|d| !(d.code == "W0101" && d.primary.0.start == par_span.start));
                let mut d = Diagnostic::error(
                    "E0107",
                    format!("`{kw}` after the `try` block: the `}}` on line {} closes `try`, not the `parallel`", self.line(close)),
                    stray,
                    format!("this `{kw}` has no `parallel` before it"),
                )
                .with_label(close, "this `}` closes the `try` block")
                .with_label(Span { start: par_span.start, end: par_span.start + 8 }, format!("the `parallel` this `{kw}` belongs to (line {})", self.line(par_span)));
                // Where `try` should end: before the `catch` that follows, if any.
                let catch_pos = self.toks[self.pos..]
                    .iter()
                    .position(|t| t.tok == Tok::Kw(Kw::Catch))
                    .map(|k| self.pos + k);
                let help = match catch_pos {
                    Some(k) if k >= 2 && self.toks[k - 1].tok == Tok::RBrace => {
                        let mission_close = self.toks[k - 1].span;
                        let last = self.toks[k - 2].span;
                        let (l_last, l_mc, l_catch) = (
                            self.line(last),
                            self.line(mission_close),
                            self.line(self.toks[k].span),
                        );
                        d = d.with_label(
                            mission_close,
                            format!(
                                "this `}}` (line {l_mc}) then closes the mission before `catch`"
                            ),
                        );
                        format!(
                            "move the `}}` from line {} to the end of line {l_last}, so that `try {{ ... }}` closes just before `catch` (line {l_catch}); then move the mission's `}}` from line {l_mc} to after the `do {{ ... }}` block, so that `catch` and `do` are inside the mission",
                            self.line(close)
                        )
                    }
                    _ => format!(
                        "remove the `}}` on line {} so that `{kw} {{` continues the `parallel`, and close `try` after its last statement, before `catch`",
                        self.line(close)
                    ),
                };
                d.with_help(help)
            }
            _ => {
                let f = found.describe();
                Diagnostic::error(
                    "E0108",
                    format!("expected `catch` after the `try` block, found {f}"),
                    stray,
                    "expected `catch`",
                )
                .with_label(try_kw, "this `try` needs `catch { ... } do { ... }`")
                .with_help("a `try` block is followed by `catch { ... } do { ... }`")
            }
        };
        if matches!(found, Tok::Kw(Kw::Or | Kw::And)) {
            self.brace_hint_given = true;
            d = d.with_note("in Fig. 5 of the RAUVI paper as printed, this brace is misplaced: the search steps belong to the `parallel`, inside `try`");
        }
        self.diags.push(d);
    }

    fn parallel(&mut self) -> PResult<Stmt> {
        let start = self.bump().span;
        let first = self.block()?;
        let mut branches = vec![first];
        let kind = match self.peek() {
            Tok::Kw(Kw::And) => ParKind::And,
            _ => ParKind::Or,
        };
        loop {
            match self.peek() {
                Tok::Kw(Kw::Or) if kind == ParKind::Or => {}
                Tok::Kw(Kw::And) if kind == ParKind::And => {}
                Tok::Kw(k @ (Kw::Or | Kw::And)) => {
                    let k = *k;
                    let d = Diagnostic::error("E0110", format!("`{}` in a `parallel` whose branches are joined with `{}`", k.as_str(), if kind == ParKind::Or { "or" } else { "and" }), self.span(), "mixed `or` and `and`")
                        .with_label(start, "this parallel")
                        .with_help("use one kind of join per `parallel`; nest a second `parallel` inside a branch for the other");
                    self.diags.push(d);
                    return Err(());
                }
                _ => break,
            }
            self.bump();
            branches.push(self.block()?);
        }
        let end = branches.last().map(|b| b.span).unwrap_or(start);
        if branches.len() == 1 {
            self.diags.push(
                Diagnostic::warning(
                    "W0101",
                    "`parallel` with a single branch",
                    start,
                    "nothing runs in parallel with this block",
                )
                .with_help("add branches with `or { ... }` / `and { ... }`, or drop `parallel`"),
            );
        }
        Ok(Stmt::Parallel {
            kind,
            branches,
            span: join(start, end),
        })
    }

    fn if_stmt(&mut self) -> PResult<Stmt> {
        let start = self.bump().span;
        let cond = self.cond()?;
        let then = self.block()?;
        let els = if self.at(&Tok::Kw(Kw::Else)) {
            self.bump();
            Some(self.block()?)
        } else {
            None
        };
        let end = els.as_ref().map(|b| b.span).unwrap_or(then.span);
        Ok(Stmt::If {
            span: join(start, end),
            cond,
            then,
            els,
        })
    }

    fn while_stmt(&mut self) -> PResult<Stmt> {
        let start = self.bump().span;
        let cond = self.cond()?;
        let body = self.block()?;
        Ok(Stmt::While {
            span: join(start, body.span),
            cond,
            body,
        })
    }
}
