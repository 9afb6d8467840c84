//! From the syntax tree to one certified Petri net, only through `petri`'s verified
//! operators; checks every call against the catalog and resolves template parameters.

use std::collections::BTreeMap;

use mission::Arg;
use petri::{CertifiedNet, NetBuilder, Source, Span, TaskNet};
use serde::Serialize;

use crate::analysis::{LoopReport, analyse_loops_in};
use crate::ast::{ArgExpr, Block, Call, Mission, ParKind, Stmt};
use crate::catalog::{Catalog, Kind, ParamType, Primitive};
use crate::diag::Diagnostic;

/// A template parameter found in the mission.
#[derive(Clone, Debug, Serialize)]
pub struct ParamUse {
    /// What the catalog expects there.
    pub expected: String,
    /// Where it is used (first use).
    #[serde(skip)]
    pub span: Span,
    /// The value it is bound to, if any.
    pub bound: Option<String>,
}

/// A compiled mission.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The mission net with its certificate.
    pub net: CertifiedNet,
    /// Template parameters by name, bound or not.
    pub params: BTreeMap<String, ParamUse>,
    /// Primitives used, by name, with how many calls.
    pub primitives: BTreeMap<String, usize>,
    /// For each `while`: which outcomes leave it.
    pub loops: Vec<LoopReport>,
    /// Warnings (the mission compiled).
    pub warnings: Vec<Diagnostic>,
}

impl Compiled {
    /// Parameters still unbound: a mission with any cannot run.
    pub fn unbound(&self) -> Vec<&str> {
        self.params
            .iter()
            .filter(|(_, u)| u.bound.is_none())
            .map(|(n, _)| n.as_str())
            .collect()
    }
}

/// Reads a parameters file (TOML: `NAME = value` with numbers, strings or booleans) into
/// the bindings `compile_mission` takes. `origin` names the file in errors.
pub fn params_from_toml(text: &str, origin: &str) -> Result<BTreeMap<String, String>, String> {
    let table: toml::Table = text
        .parse()
        .map_err(|e| format!("parameters {origin}: {e}"))?;
    params_from_table(table, origin)
}

/// Parameter bindings from a parsed TOML table (`NAME = value`), as [`params_from_toml`].
pub fn params_from_table(
    table: toml::Table,
    origin: &str,
) -> Result<BTreeMap<String, String>, String> {
    let mut out = BTreeMap::new();
    for (k, v) in table {
        let s = match v {
            toml::Value::String(s) => s,
            toml::Value::Integer(i) => i.to_string(),
            toml::Value::Float(f) => f.to_string(),
            toml::Value::Boolean(b) => b.to_string(),
            other => {
                return Err(format!(
                    "parameters {origin}: `{k}` = {other} is not a number, string or symbol"
                ));
            }
        };
        if !is_param_name(&k) {
            return Err(format!(
                "parameters {origin}: `{k}` is not a parameter name (upper case, digits and `_`)"
            ));
        }
        out.insert(k, s);
    }
    Ok(out)
}

/// Whether an identifier names a template parameter: upper case, digits and `_`, with a letter.
pub fn is_param_name(s: &str) -> bool {
    s.chars().any(|c| c.is_ascii_uppercase())
        && s.chars()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
}

struct Compiler<'a> {
    src: &'a str,
    catalog: &'a Catalog,
    bindings: &'a BTreeMap<String, String>,
    b: NetBuilder,
    diags: Vec<Diagnostic>,
    params: BTreeMap<String, ParamUse>,
    primitives: BTreeMap<String, usize>,
}

/// Compiles a parsed mission. `bindings` gives values to template parameters (`NAME` → text
/// as typed; checked against the type the catalog expects where the parameter is used).
pub fn compile_mission(
    src: &str,
    mission: &Mission,
    catalog: &Catalog,
    bindings: &BTreeMap<String, String>,
) -> Result<Compiled, Vec<Diagnostic>> {
    let mut c = Compiler {
        src,
        catalog,
        bindings,
        b: NetBuilder::new(),
        diags: Vec::new(),
        params: BTreeMap::new(),
        primitives: BTreeMap::new(),
    };
    let root = c.block(&mission.body, "mission");
    for name in bindings.keys() {
        if !c.params.contains_key(name) {
            c.diags.push(
                Diagnostic::warning(
                    "W0201",
                    format!("parameter `{name}` is bound but the mission does not use it"),
                    mission.span,
                    "this mission",
                )
                .with_help(format!(
                    "used parameters: {}",
                    c.params.keys().cloned().collect::<Vec<_>>().join(", ")
                )),
            );
        }
    }
    let root = match root {
        Some(r) if !c.diags.iter().any(Diagnostic::is_error) => r,
        _ => return Err(c.diags),
    };
    let net = match c.b.finish(root) {
        Ok(n) => n,
        Err(e) => {
            c.diags.push(Diagnostic::error(
                "E0299",
                format!("internal composition error: {e}"),
                mission.span,
                "here",
            ));
            return Err(c.diags);
        }
    };
    for f in net.certificate().findings() {
        let petri::Finding::EventlessLoop { origin } = f;
        let o = net.net().origin(*origin);
        let span = o.span.unwrap_or(mission.span);
        c.diags.push(
            Diagnostic::error("E0201", "this loop can go round without waiting for any event", span, "condition and body may both end ok at once")
                .with_help("the executive would fire it forever without sleeping; make the condition or the body wait for something (a condition, an action, a timer)"),
        );
    }
    if c.diags.iter().any(Diagnostic::is_error) {
        return Err(c.diags);
    }
    let (loops, lints) = analyse_loops_in(mission, catalog, src);
    c.diags.extend(lints);
    Ok(Compiled {
        net,
        params: c.params,
        primitives: c.primitives,
        loops,
        warnings: c.diags,
    })
}

fn structure_label(s: &Stmt) -> &'static str {
    match s {
        Stmt::Call(_) => "task",
        Stmt::Try { .. } => "try-catch-do",
        Stmt::Parallel {
            kind: ParKind::Or, ..
        } => "parallel-or",
        Stmt::Parallel {
            kind: ParKind::And, ..
        } => "parallel-and",
        Stmt::If { els: Some(_), .. } => "if-then-else",
        Stmt::If { els: None, .. } => "if-then",
        Stmt::While { .. } => "while-do",
    }
}

impl Compiler<'_> {
    fn block(&mut self, b: &Block, label: &'static str) -> Option<TaskNet> {
        let kids: Vec<Option<TaskNet>> = b.stmts.iter().map(|s| self.stmt(s)).collect();
        if kids.iter().any(Option::is_none) {
            return None;
        }
        let kids: Vec<TaskNet> = kids.into_iter().flatten().collect();
        self.b.sequence(Source::at(label, b.span), kids).ok()
    }

    fn stmt(&mut self, s: &Stmt) -> Option<TaskNet> {
        let label = structure_label(s);
        match s {
            Stmt::Call(c) => self.call(c),
            Stmt::Try {
                body,
                catch,
                handler,
                span,
            } => {
                let (t, c, d) = (
                    self.block(body, "try"),
                    self.block(catch, "catch"),
                    self.block(handler, "do"),
                );
                self.b
                    .try_catch_do(Source::at(label, *span), t?, c?, d?)
                    .ok()
            }
            Stmt::Parallel {
                kind,
                branches,
                span,
            } => {
                let kids: Vec<Option<TaskNet>> =
                    branches.iter().map(|b| self.block(b, "branch")).collect();
                let kids: Option<Vec<TaskNet>> = kids.into_iter().collect();
                let kids = kids?;
                match kind {
                    ParKind::Or => self.b.parallel_or(Source::at(label, *span), kids).ok(),
                    ParKind::And => self.b.parallel_and(Source::at(label, *span), kids).ok(),
                }
            }
            Stmt::If {
                cond,
                then,
                els,
                span,
            } => {
                let c = self.block(cond, "condition");
                let t = self.block(then, "then");
                let e = els.as_ref().map(|e| self.block(e, "else"));
                let e = match e {
                    Some(None) => return None,
                    Some(Some(e)) => Some(e),
                    None => None,
                };
                self.b
                    .if_then_else(Source::at(label, *span), c?, t?, e)
                    .ok()
            }
            Stmt::While { cond, body, span } => {
                let (c, b) = (self.block(cond, "condition"), self.block(body, "body"));
                self.b.while_do(Source::at(label, *span), c?, b?).ok()
            }
        }
    }

    fn call(&mut self, c: &Call) -> Option<TaskNet> {
        let Some(prim) = self.catalog.get(&c.name) else {
            let mut d = Diagnostic::error(
                "E0202",
                format!("unknown primitive `{}`", c.name),
                c.name_span,
                "not in the catalog",
            );
            let similar = self.catalog.similar(&c.name);
            if let Some(first) = similar.first() {
                let sig = self
                    .catalog
                    .get(first)
                    .map(Primitive::signature)
                    .unwrap_or_default();
                d = d.with_help(format!("did you mean `{first}`? it is `{sig}`"));
                if similar.len() > 1 {
                    d = d.with_note(format!("other close names: {}", similar[1..].join(", ")));
                }
            } else {
                d = d.with_help("add it to the catalog, or check the spelling");
            }
            self.diags.push(d);
            return None;
        };
        *self.primitives.entry(c.name.clone()).or_default() += 1;
        let required = prim.params.iter().filter(|p| p.default.is_none()).count();
        if c.args.len() < required || c.args.len() > prim.params.len() {
            let most = prim.params.len();
            let plural = if most == 1 { "" } else { "s" };
            let want = if required == most {
                format!("{most}")
            } else {
                format!("{required} to {most}")
            };
            self.diags.push(
                Diagnostic::error(
                    "E0203",
                    format!(
                        "`{}` takes {want} argument{plural}, {} given",
                        c.name,
                        c.args.len()
                    ),
                    c.span,
                    format!("expected {want} argument{plural}"),
                )
                .with_help(format!("the catalog defines `{}`", prim.signature())),
            );
            return None;
        }
        let mut args = Vec::with_capacity(c.args.len());
        let mut ok = true;
        for (a, p) in c.args.iter().zip(&prim.params) {
            match self.arg(a, p, prim) {
                Some(v) => args.push(v),
                None => ok = false,
            }
        }
        if !ok {
            return None;
        }
        // Arguments left out get the catalog's defaults.
        args.extend(
            prim.params[c.args.len()..]
                .iter()
                .filter_map(|p| p.default.clone()),
        );
        let label = self
            .src
            .get(c.span.start as usize..c.span.end as usize)
            .map(|s| s.split_whitespace().collect::<Vec<_>>().join(" "))
            .unwrap_or_else(|| c.to_string());
        let src = Source::at(label, c.span);
        Some(match &prim.kind {
            Kind::Builtin(k) => {
                let t = k.certified().ok()?;
                self.b.task(t, prim.name.clone(), args, src)
            }
            Kind::Custom(t) => self.b.task(t, prim.name.clone(), args, src),
        })
    }

    fn arg(&mut self, a: &ArgExpr, p: &crate::catalog::Param, prim: &Primitive) -> Option<Arg> {
        let bad = |this: &mut Self, what: String| {
            this.diags.push(
                Diagnostic::error(
                    "E0204",
                    format!(
                        "argument `{}` of `{}` must be {}, found {what}",
                        p.name,
                        prim.name,
                        p.ty.describe()
                    ),
                    a.span(),
                    format!("expected {}", p.ty.describe()),
                )
                .with_help(format!("the catalog defines `{}`", prim.signature())),
            );
            None
        };
        match (a, &p.ty) {
            (ArgExpr::Number(x, s), ParamType::Number | ParamType::Integer) => {
                if matches!(p.ty, ParamType::Integer) && x.fract() != 0.0 {
                    return bad(self, format!("`{x}`"));
                }
                self.range(*x, *s, p, prim)?;
                Some(Arg::Number(*x))
            }
            (ArgExpr::Str(t, _), ParamType::Text) => match p.check_text(t) {
                Ok(()) => Some(Arg::Text(t.clone())),
                Err(why) => {
                    self.diags.push(
                        Diagnostic::error(
                            "E0204",
                            format!(
                                "argument `{}` of `{}` must be a \"{}\" list: \"{t}\" ({why})",
                                p.name,
                                prim.name,
                                p.text_form()
                            ),
                            a.span(),
                            format!("expected \"{}\" (numbers)", p.text_form()),
                        )
                        .with_help(format!("the catalog defines `{}`", prim.signature())),
                    );
                    None
                }
            },
            (ArgExpr::Ident(name, _), ParamType::Enum { values, aliases })
                if values.contains(name) || aliases.contains_key(name) =>
            {
                Some(Arg::Symbol(
                    aliases.get(name).cloned().unwrap_or_else(|| name.clone()),
                ))
            }
            (ArgExpr::Ident(name, s), _) if is_param_name(name) => self.param(name, *s, p, prim),
            (ArgExpr::Ident(name, _), ParamType::Enum { values, .. })
                if values.contains(&name.to_uppercase()) =>
            {
                bad(
                    self,
                    format!(
                        "`{name}` (did you mean `{}`? symbols are upper case)",
                        name.to_uppercase()
                    ),
                )
            }
            (ArgExpr::Ident(name, _), _) => bad(
                self,
                format!("`{name}` (template parameters are written in upper case)"),
            ),
            (ArgExpr::Number(x, _), _) => bad(self, format!("the number `{x}`")),
            (ArgExpr::Str(_, _), _) => bad(self, "a string".into()),
        }
    }

    fn range(
        &mut self,
        x: f64,
        s: Span,
        p: &crate::catalog::Param,
        prim: &Primitive,
    ) -> Option<()> {
        let unit = p
            .unit
            .as_deref()
            .map(|u| format!(" {u}"))
            .unwrap_or_default();
        let out = match (p.min, p.max) {
            (Some(lo), _) if x < lo => Some(format!("at least {lo}{unit}")),
            (_, Some(hi)) if x > hi => Some(format!("at most {hi}{unit}")),
            _ => None,
        };
        if let Some(limit) = out {
            self.diags.push(
                Diagnostic::error(
                    "E0205",
                    format!("`{x}` is out of range for `{}` of `{}`", p.name, prim.name),
                    s,
                    format!("must be {limit}"),
                )
                .with_help(format!("the catalog defines `{}`", prim.signature())),
            );
            return None;
        }
        Some(())
    }

    /// A template parameter: recorded, and replaced by its bound value if there is one.
    fn param(
        &mut self,
        name: &str,
        s: Span,
        p: &crate::catalog::Param,
        prim: &Primitive,
    ) -> Option<Arg> {
        let expected = p.ty.describe();
        match self.params.get(name) {
            Some(u) if u.expected != expected => {
                let first = u.span;
                let prev = u.expected.clone();
                self.diags.push(
                    Diagnostic::error(
                        "E0206",
                        format!(
                            "parameter `{name}` is used as {expected} here and as {prev} before"
                        ),
                        s,
                        format!("{expected} here"),
                    )
                    .with_label(first, format!("{prev} here"))
                    .with_help("use two parameters, one per type"),
                );
                return None;
            }
            Some(_) => {}
            None => {
                self.params.insert(
                    name.to_string(),
                    ParamUse {
                        expected: expected.clone(),
                        span: s,
                        bound: self.bindings.get(name).cloned(),
                    },
                );
            }
        }
        let Some(text) = self.bindings.get(name) else {
            return Some(Arg::Param(name.to_string()));
        };
        let value = match &p.ty {
            ParamType::Number | ParamType::Integer => match text.trim().parse::<f64>() {
                Ok(x)
                    if x.is_finite() && (matches!(p.ty, ParamType::Number) || x.fract() == 0.0) =>
                {
                    self.range(x, s, p, prim)?;
                    Some(Arg::Number(x))
                }
                _ => None,
            },
            ParamType::Text => match p.check_text(text) {
                Ok(()) => Some(Arg::Text(text.clone())),
                Err(why) => {
                    self.diags.push(
                        Diagnostic::error(
                            "E0207",
                            format!(
                                "parameter `{name}` = `{text}` is not a `{}` list: {why}",
                                p.text_form()
                            ),
                            s,
                            format!("`{}` of `{}` is \"{}\"", p.name, prim.name, p.text_form()),
                        )
                        .with_help(format!(
                            "bind it to `{}` (numbers; pixels and degrees from the HMI)",
                            p.text_form()
                        )),
                    );
                    return None;
                }
            },
            ParamType::Enum { values, aliases } => {
                let t = text.trim();
                if values.iter().any(|v| v == t) {
                    Some(Arg::Symbol(t.to_string()))
                } else {
                    aliases.get(t).map(|v| Arg::Symbol(v.clone()))
                }
            }
        };
        if value.is_none() {
            self.diags.push(
                Diagnostic::error(
                    "E0207",
                    format!("parameter `{name}` = `{text}` is not {expected}"),
                    s,
                    format!("`{}` of `{}` is {expected}", p.name, prim.name),
                )
                .with_help(format!("bind it to {expected}")),
            );
        }
        value
    }
}
