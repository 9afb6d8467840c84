//! Composition: instantiating certified templates and applying the operators (sequence,
//! try-catch-do, parallel-or, parallel-and, if-then-else, while-do) in one append-only net.
//!
//! Every operator's glue is written once here and is the same code that
//! [`crate::operators`] verifies exhaustively over abstract child blocks, so what is proved is
//! what missions are built from. Building is linear in the size of the result.

use std::borrow::Cow;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::certificate::{Certificate, CertifiedNet, Finding};
use crate::net::{
    Interface, LocalName, Net, Origin, OriginId, OriginKind, PlaceId, Span, Task, Trigger,
};
use crate::template::{CertifiedTemplate, Facts, interface_places};
use mission::{Action, Arg, TaskId};

static NEXT_BUILDER: AtomicU64 = AtomicU64::new(1);

/// Marks a resolved entry of the alias table during compaction.
const REP: u32 = 1 << 31;

/// How the caller names a task or structure: a label and an optional source span.
#[derive(Clone, Debug)]
pub struct Source {
    /// Label shown in traces and pictures.
    pub label: Cow<'static, str>,
    /// Where in the source.
    pub span: Option<Span>,
}

impl Source {
    /// A label without a span.
    pub fn label(label: impl Into<Cow<'static, str>>) -> Self {
        Self {
            label: label.into(),
            span: None,
        }
    }
    /// A label with a span.
    pub fn at(label: impl Into<Cow<'static, str>>, span: Span) -> Self {
        Self {
            label: label.into(),
            span: Some(span),
        }
    }
}

/// A task or structure built in a [`NetBuilder`]: its interface and what is known of it.
/// Not `Clone`: each block is used by exactly one parent.
#[derive(Debug)]
pub struct TaskNet {
    iface: Interface,
    origin: OriginId,
    builder: u64,
    facts: Facts,
}

impl TaskNet {
    /// Its interface places.
    pub fn interface(&self) -> Interface {
        self.iface
    }
    /// Its provenance node.
    pub fn origin(&self) -> OriginId {
        self.origin
    }
    /// What is known of its behaviour.
    pub fn facts(&self) -> Facts {
        self.facts
    }
}

/// Why an operator could not be applied.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BuildError {
    /// A block from another builder was passed in.
    #[error("a task net from another builder was used")]
    ForeignTaskNet,
    /// A template could not be certified (a bug if it is a built-in one).
    #[error("template not certified: {0}")]
    Uncertified(String),
    /// A fixed-arity operator was given the wrong number of blocks.
    #[error("{operator} takes {expected} blocks, {got} given")]
    Arity {
        /// The operator.
        operator: &'static str,
        /// How many it takes.
        expected: usize,
        /// How many were given.
        got: usize,
    },
}

/// Append-only builder of one composed net.
///
/// Tasks are instances of certified templates; operators compose them; `finish` returns the
/// net with its certificate, proved by construction:
///
/// ```
/// use petri::{NetBuilder, PrimitiveKind, Source};
///
/// let action = PrimitiveKind::Action.certified().expect("a built-in template");
/// let mut b = NetBuilder::new();
/// let goto = b.task(action, "Goto", vec![], Source::label("Goto"));
/// let surface = b.task(action, "Surface", vec![], Source::label("Surface"));
/// let root = b.sequence(Source::label("mission"), vec![goto, surface])?;
/// let net = b.finish(root)?;
/// assert!(net.is_proved());
/// assert_eq!(net.certificate().tasks(), 2);
/// # Ok::<(), petri::BuildError>(())
/// ```
pub struct NetBuilder {
    net: Net,
    id: u64,
    cert: Certificate,
    /// Union-find over places: fused places (sequence, if, while) share one representative,
    /// resolved once in [`NetBuilder::finish`].
    alias: Vec<u32>,
}

impl Default for NetBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl NetBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self {
            net: Net::new(),
            id: NEXT_BUILDER.fetch_add(1, Ordering::Relaxed),
            cert: Certificate::construction(),
            alias: Vec::new(),
        }
    }

    /// Pre-allocates for about `tasks` primitive tasks.
    pub fn with_capacity(tasks: usize) -> Self {
        let mut b = Self::new();
        b.net.places.reserve(tasks * 12);
        b.net.transitions.reserve(tasks * 8);
        b.net.pre_arcs.reserve(tasks * 16);
        b.net.post_arcs.reserve(tasks * 16);
        b.net.origins.reserve(tasks * 2);
        b.net.tasks.reserve(tasks);
        b.net.interfaces.reserve(tasks * 2);
        b.alias.reserve(tasks * 12);
        b
    }

    fn find(&mut self, p: PlaceId) -> PlaceId {
        let mut r = p.0;
        while (r as usize) < self.alias.len() && self.alias[r as usize] != r {
            r = self.alias[r as usize];
        }
        // Path compression.
        let mut c = p.0;
        while (c as usize) < self.alias.len() && self.alias[c as usize] != r {
            let next = self.alias[c as usize];
            self.alias[c as usize] = r;
            c = next;
        }
        PlaceId(r)
    }

    /// Fuses two places into one (the one created first stays the representative).
    fn fuse(&mut self, a: PlaceId, b: PlaceId) {
        while self.alias.len() < self.net.places.len() {
            let n = self.alias.len() as u32;
            self.alias.push(n);
        }
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = if ra.0 < rb.0 { (ra, rb) } else { (rb, ra) };
            self.alias[hi.index()] = lo.0;
        }
    }

    /// Resolves fused places: renumbers representatives densely and rewrites every arc,
    /// the rest marking and the recorded interfaces. Linear in the size of the net.
    fn resolve_fusion(&mut self) {
        if self.alias.is_empty() {
            return;
        }
        let np = self.net.places.len();
        while self.alias.len() < np {
            let n = self.alias.len() as u32;
            self.alias.push(n);
        }
        // Representatives are the smallest index of their class and every alias points
        // lower, so in increasing order `alias[alias[p]]` is already a representative: one
        // pass resolves every class. Compacting in place then never overwrites a place that
        // is still to be read.
        for p in 0..np {
            let up = self.alias[p] as usize;
            self.alias[p] = self.alias[up];
        }
        let mut kept = 0u32;
        for p in 0..np {
            if self.alias[p] as usize == p {
                self.net.places.swap(kept as usize, p);
                self.alias[p] = kept | REP;
                kept += 1;
            }
        }
        self.net.places.truncate(kept as usize);
        for p in 0..np {
            if self.alias[p] & REP == 0 {
                let r = self.alias[p] as usize;
                self.alias[p] = self.alias[r];
            }
        }
        let alias = &self.alias;
        let m = |p: &mut PlaceId| p.0 = alias[p.index()] & !REP;
        self.net.pre_arcs.iter_mut().for_each(m);
        self.net.post_arcs.iter_mut().for_each(m);
        self.net.rest.iter_mut().for_each(m);
        for (_, i) in self.net.interfaces.iter_mut() {
            for p in [
                &mut i.begin,
                &mut i.abort,
                &mut i.ok,
                &mut i.fail,
                &mut i.aborted,
            ] {
                m(p);
            }
        }
        self.alias.clear();
    }

    /// The net built so far.
    pub fn net(&self) -> &Net {
        &self.net
    }

    /// Instantiates a certified template as a task of `primitive` with `args`.
    pub fn task(
        &mut self,
        template: &CertifiedTemplate,
        primitive: impl Into<Arc<str>>,
        args: Vec<Arg>,
        src: Source,
    ) -> TaskNet {
        let t = template.template();
        let origin = self.net.add_origin(Origin {
            label: src.label,
            kind: OriginKind::Task,
            span: src.span,
            parent: None,
        });
        let task_id = if t.net.tasks.is_empty() {
            None
        } else {
            Some(self.net.add_task(Task {
                primitive: primitive.into(),
                template: template.name_arc(),
                args,
                origin,
            }))
        };
        let base = self.net.places.len() as u32;
        for p in &t.net.places {
            self.net.add_place(origin, p.name.clone());
        }
        let map = |p: PlaceId| PlaceId(p.0 + base);
        let map_task = |_: TaskId| task_id.unwrap_or(TaskId(0));
        let mut pre = Vec::with_capacity(4);
        let mut post = Vec::with_capacity(4);
        for (tid, tr) in t.net.transitions() {
            pre.clear();
            post.clear();
            pre.extend(t.net.pre(tid).iter().map(|&p| map(p)));
            post.extend(t.net.post(tid).iter().map(|&p| map(p)));
            let trigger = match &tr.trigger {
                Trigger::Internal => Trigger::Internal,
                Trigger::Event { task, event } => Trigger::Event {
                    task: map_task(*task),
                    event: event.clone(),
                },
            };
            let action = tr.action.map(|a| Action {
                task: map_task(a.task),
                verb: a.verb,
            });
            self.net
                .add_transition(origin, tr.name.clone(), trigger, action, &pre, &post);
        }
        for &p in &t.net.rest {
            self.net.add_rest_token(map(p));
        }
        let i = t.interface;
        let iface = Interface {
            begin: map(i.begin),
            abort: map(i.abort),
            ok: map(i.ok),
            fail: map(i.fail),
            aborted: map(i.aborted),
        };
        self.net.record_interface(origin, iface);
        self.cert.tasks += 1;
        if !self.cert.templates.contains(&t.name) {
            self.cert.templates.push(t.name.clone());
        }
        TaskNet {
            iface,
            origin,
            builder: self.id,
            facts: template.facts(),
        }
    }

    /// Finishes the net with `root` as its top block.
    pub fn finish(mut self, root: TaskNet) -> Result<CertifiedNet, BuildError> {
        if root.builder != self.id {
            return Err(BuildError::ForeignTaskNet);
        }
        let root_origin = root.origin;
        self.resolve_fusion();
        let interface = self
            .net
            .interfaces
            .iter()
            .rev()
            .find(|(o, _)| *o == root_origin)
            .map(|(_, i)| *i)
            .unwrap_or(root.iface);
        Ok(CertifiedNet {
            net: self.net,
            interface,
            certificate: self.cert,
            facts: root.facts,
        })
    }

    fn check(&self, children: &[&TaskNet]) -> Result<(), BuildError> {
        if children.iter().any(|c| c.builder != self.id) {
            return Err(BuildError::ForeignTaskNet);
        }
        Ok(())
    }

    fn structure(&mut self, src: Source, children: &[&TaskNet]) -> Glue<'_> {
        let o = self.net.add_origin(Origin {
            label: src.label,
            kind: OriginKind::Structure,
            span: src.span,
            parent: None,
        });
        for c in children {
            self.net.set_parent(c.origin, o);
        }
        let iface = interface_places(&mut self.net, o);
        self.net.record_interface(o, iface);
        self.cert.structures += 1;
        Glue {
            net: &mut self.net,
            o,
            i: iface,
        }
    }

    fn done(&self, g_o: OriginId, iface: Interface, facts: Facts) -> TaskNet {
        TaskNet {
            iface,
            origin: g_o,
            builder: self.id,
            facts,
        }
    }

    /// `A; B; ...`: runs the blocks in order; the first failure ends the sequence with a
    /// failure (later blocks do not run); ok when the last one ends ok. An empty sequence
    /// ends ok at once; a sequence of one block is that block.
    pub fn sequence(
        &mut self,
        src: Source,
        mut children: Vec<TaskNet>,
    ) -> Result<TaskNet, BuildError> {
        if children.len() == 1
            && let Some(only) = children.pop()
        {
            self.check(&[&only])?;
            return Ok(only);
        }
        let refs: Vec<&TaskNet> = children.iter().collect();
        self.check(&refs)?;
        let id = self.id;
        let g = self.structure(src, &refs);
        if children.is_empty() {
            return Ok(g.empty(id));
        }
        // Fusion, no glue: seq.begin = c1.begin, c(k).ok = c(k+1).begin, c(n).ok = seq.ok;
        // Fail, Abort and Aborted are shared by all children (only one runs at a time, and
        // only a running child can take the Abort).
        let (o, iface) = (g.o, g.i);
        let n = children.len();
        self.fuse(children[0].iface.begin, iface.begin);
        for k in 0..n {
            let ci = children[k].iface;
            if k + 1 < n {
                self.fuse(ci.ok, children[k + 1].iface.begin);
            } else {
                self.fuse(ci.ok, iface.ok);
            }
            self.fuse(ci.fail, iface.fail);
            self.fuse(ci.abort, iface.abort);
            self.fuse(ci.aborted, iface.aborted);
        }
        let mut facts = Facts {
            instant_ok: true,
            instant_fail: false,
        };
        for c in &children {
            facts.instant_fail |= facts.instant_ok && c.facts.instant_fail;
            facts.instant_ok &= c.facts.instant_ok;
        }
        Ok(self.done(o, iface, facts))
    }

    /// `try {T} catch {C} do {D}`: T and C start together. T ends first → C is cancelled and
    /// the structure ends with T's outcome. C ends first (ok or fail) → T is aborted and D
    /// runs; the structure ends with D's outcome.
    pub fn try_catch_do(
        &mut self,
        src: Source,
        t: TaskNet,
        c: TaskNet,
        d: TaskNet,
    ) -> Result<TaskNet, BuildError> {
        self.check(&[&t, &c, &d])?;
        let mut g = self.structure(src, &[&t, &c, &d]);
        let (i, ti, ci, di) = (g.i, t.iface, c.iface, d.iface);
        let run = g.place("run");
        let drun = g.place("do_run");
        g.t("start", &[i.begin], &[ti.begin, ci.begin, run]);
        let w_ok = g.settle(&ci, "cancel_catch_ok", None, &[i.ok]);
        let w_fail = g.settle(&ci, "cancel_catch_fail", None, &[i.fail]);
        g.t("try_ok", &[ti.ok, run], &[ci.abort, w_ok]);
        g.t("try_fail", &[ti.fail, run], &[ci.abort, w_fail]);
        let w_do = g.settle(&ti, "abort_try", None, &[di.begin, drun]);
        g.t("catch_ok", &[ci.ok, run], &[ti.abort, w_do]);
        g.t("catch_fail", &[ci.fail, run], &[ti.abort, w_do]);
        g.t("do_ok", &[di.ok, drun], &[i.ok]);
        g.t("do_fail", &[di.fail, drun], &[i.fail]);
        let s_t = g.place("settled_try");
        let s_c = g.place("settled_catch");
        let wa_t = g.settle(&ti, "abort_w_try", None, &[s_t]);
        let wa_c = g.settle(&ci, "abort_w_catch", None, &[s_c]);
        g.t("abort", &[i.abort, run], &[ti.abort, ci.abort, wa_t, wa_c]);
        g.t("aborted", &[s_t, s_c], &[i.aborted]);
        let wa_d = g.settle(&di, "abort_w_do", None, &[i.aborted]);
        g.t("abort_do", &[i.abort, drun], &[di.abort, wa_d]);
        let c_ends = c.facts.instant_ok || c.facts.instant_fail;
        let facts = Facts {
            instant_ok: t.facts.instant_ok || (c_ends && d.facts.instant_ok),
            instant_fail: t.facts.instant_fail || (c_ends && d.facts.instant_fail),
        };
        let (o, iface) = (g.o, g.i);
        Ok(self.done(o, iface, facts))
    }

    /// `parallel {A} or {B} ...`: all branches start; the first to end aborts the others and
    /// the structure ends with that branch's outcome once all have stopped.
    pub fn parallel_or(
        &mut self,
        src: Source,
        children: Vec<TaskNet>,
    ) -> Result<TaskNet, BuildError> {
        if children.len() <= BROADCAST_MAX_BRANCHES {
            self.parallel_or_broadcast(src, children)
        } else {
            self.parallel(src, children, Join::Or)
        }
    }

    /// Parallel-or in the linear shape whatever the number of branches (what
    /// [`NetBuilder::parallel_or`] uses above [`BROADCAST_MAX_BRANCHES`] branches); exposed so
    /// that the wide shape is verified at small arities too.
    pub fn parallel_or_wide(
        &mut self,
        src: Source,
        children: Vec<TaskNet>,
    ) -> Result<TaskNet, BuildError> {
        self.parallel(src, children, Join::Or)
    }

    /// Parallel-or for few branches: the first branch to end aborts all the others in the same
    /// firing (fewer intermediate markings to explore); its transitions have O(n) arcs each,
    /// so wide parallels use the linear shape of [`NetBuilder::parallel`] instead.
    fn parallel_or_broadcast(
        &mut self,
        src: Source,
        children: Vec<TaskNet>,
    ) -> Result<TaskNet, BuildError> {
        let refs: Vec<&TaskNet> = children.iter().collect();
        self.check(&refs)?;
        let id = self.id;
        let mut g = self.structure(src, &refs);
        let i = g.i;
        if children.is_empty() {
            return Ok(g.empty(id));
        }
        let n = children.len();
        let run = g.place("run");
        let res_ok = g.place("res_ok");
        let res_fail = g.place("res_fail");
        let res_ab = g.place("res_aborted");
        let s: Vec<PlaceId> = (0..n).map(|k| g.place_i("settled", k + 1)).collect();
        let w: Vec<PlaceId> = children
            .iter()
            .enumerate()
            .map(|(k, c)| g.settle(&c.iface, "w", Some(k + 1), &[s[k]]))
            .collect();
        let mut post: Vec<PlaceId> = children.iter().map(|c| c.iface.begin).collect();
        post.push(run);
        g.t("start", &[i.begin], &post);
        for (k, c) in children.iter().enumerate() {
            for (role, out, res) in [
                ("first_ok", c.iface.ok, res_ok),
                ("first_fail", c.iface.fail, res_fail),
            ] {
                let mut post = Vec::with_capacity(2 * n);
                for (j, cj) in children.iter().enumerate() {
                    if j != k {
                        post.push(cj.iface.abort);
                        post.push(w[j]);
                    }
                }
                post.push(s[k]);
                post.push(res);
                g.t_i(role, k + 1, &[out, run], &post);
            }
        }
        let mut post = Vec::with_capacity(2 * n + 1);
        for (j, cj) in children.iter().enumerate() {
            post.push(cj.iface.abort);
            post.push(w[j]);
        }
        post.push(res_ab);
        g.t("abort", &[i.abort, run], &post);
        for (role, res, out) in [
            ("end_ok", res_ok, i.ok),
            ("end_fail", res_fail, i.fail),
            ("end_aborted", res_ab, i.aborted),
        ] {
            let mut pre = s.clone();
            pre.push(res);
            g.t(role, &pre, &[out]);
        }
        let facts = Facts {
            instant_ok: children.iter().any(|c| c.facts.instant_ok),
            instant_fail: children.iter().any(|c| c.facts.instant_fail),
        };
        let (o, iface) = (g.o, g.i);
        Ok(self.done(o, iface, facts))
    }

    /// `parallel {A} and {B} ...`: all branches start; ok when all end ok. The first failure
    /// aborts the branches still running and the structure ends with a failure.
    pub fn parallel_and(
        &mut self,
        src: Source,
        children: Vec<TaskNet>,
    ) -> Result<TaskNet, BuildError> {
        self.parallel(src, children, Join::And)
    }

    /// Both parallels share one shape, linear in the number of branches: every branch has an
    /// `active` place; the end of the race (or the structure's own abort) marks `stopping`,
    /// which each `cancel_k` reads to abort branch k if it is still active; `settled_k` joins.
    fn parallel(
        &mut self,
        src: Source,
        children: Vec<TaskNet>,
        join: Join,
    ) -> Result<TaskNet, BuildError> {
        let refs: Vec<&TaskNet> = children.iter().collect();
        self.check(&refs)?;
        let id = self.id;
        let mut g = self.structure(src, &refs);
        let i = g.i;
        if children.is_empty() {
            return Ok(g.empty(id));
        }
        let n = children.len();
        let run = g.place("run");
        let ph = g.place("stopping");
        // Parallel-and ends ok through `all_ok`, so only parallel-or has an ok verdict.
        let v_ok = (join == Join::Or).then(|| g.place("verdict_ok"));
        let v_fail = g.place("verdict_fail");
        let v_ab = g.place("verdict_aborted");
        let act: Vec<PlaceId> = (0..n).map(|k| g.place_i("active", k + 1)).collect();
        let s: Vec<PlaceId> = (0..n).map(|k| g.place_i("settled", k + 1)).collect();
        let mut post: Vec<PlaceId> = children.iter().map(|c| c.iface.begin).collect();
        post.extend_from_slice(&act);
        post.push(run);
        g.t("start", &[i.begin], &post);
        g.t("abort", &[i.abort, run], &[ph, v_ab]);
        let done: Vec<PlaceId> = match join {
            Join::And => (0..n).map(|k| g.place_i("done", k + 1)).collect(),
            Join::Or => Vec::new(),
        };
        for (k, c) in children.iter().enumerate() {
            let ci = c.iface;
            match v_ok {
                Some(v_ok) => {
                    g.t_i("first_ok", k + 1, &[ci.ok, act[k], run], &[s[k], ph, v_ok]);
                    g.t_i("late_ok", k + 1, &[ci.ok, act[k], ph], &[s[k], ph]);
                }
                None => {
                    g.t_i("branch_ok", k + 1, &[ci.ok, act[k]], &[done[k]]);
                    g.t_i("collect", k + 1, &[done[k], ph], &[s[k], ph]);
                }
            }
            g.t_i(
                "first_fail",
                k + 1,
                &[ci.fail, act[k], run],
                &[s[k], ph, v_fail],
            );
            g.t_i("late_fail", k + 1, &[ci.fail, act[k], ph], &[s[k], ph]);
            let w = g.settle(&ci, "w", Some(k + 1), &[s[k]]);
            g.t_i("cancel", k + 1, &[act[k], ph], &[ci.abort, w, ph]);
        }
        if join == Join::And {
            let mut pre = done.clone();
            pre.push(run);
            g.t("all_ok", &pre, &[i.ok]);
        }
        for (role, v, out) in [
            ("end_ok", v_ok, i.ok),
            ("end_fail", Some(v_fail), i.fail),
            ("end_aborted", Some(v_ab), i.aborted),
        ] {
            let Some(v) = v else { continue };
            let mut pre = s.clone();
            pre.push(ph);
            pre.push(v);
            g.t(role, &pre, &[out]);
        }
        let facts = match join {
            Join::Or => Facts {
                instant_ok: children.iter().any(|c| c.facts.instant_ok),
                instant_fail: children.iter().any(|c| c.facts.instant_fail),
            },
            Join::And => Facts {
                instant_ok: children.iter().all(|c| c.facts.instant_ok),
                instant_fail: children.iter().any(|c| c.facts.instant_fail),
            },
        };
        let (o, iface) = (g.o, g.i);
        Ok(self.done(o, iface, facts))
    }

    /// `if (C) {T} else {E}`: runs C; ok → T, fail → E; ends with the outcome of the branch
    /// taken. Without `else`, a failed condition ends the structure ok.
    pub fn if_then_else(
        &mut self,
        src: Source,
        cond: TaskNet,
        then: TaskNet,
        els: Option<TaskNet>,
    ) -> Result<TaskNet, BuildError> {
        let mut refs = vec![&cond, &then];
        if let Some(e) = &els {
            refs.push(e);
        }
        self.check(&refs)?;
        let g = self.structure(src, &refs);
        let (o, i, ci, ti) = (g.o, g.i, cond.iface, then.iface);
        // Fusion, no glue: cond.ok = then.begin, cond.fail = else.begin (or the if's ok);
        // the branches share the if's ok and fail; all share Abort and Aborted.
        self.fuse(i.begin, ci.begin);
        self.fuse(ci.ok, ti.begin);
        self.fuse(ti.ok, i.ok);
        self.fuse(ti.fail, i.fail);
        for c in [ci, ti] {
            self.fuse(c.abort, i.abort);
            self.fuse(c.aborted, i.aborted);
        }
        let c = cond.facts;
        let t = then.facts;
        let facts = if let Some(e) = &els {
            let ei = e.iface;
            self.fuse(ci.fail, ei.begin);
            self.fuse(ei.ok, i.ok);
            self.fuse(ei.fail, i.fail);
            self.fuse(ei.abort, i.abort);
            self.fuse(ei.aborted, i.aborted);
            let e = e.facts;
            Facts {
                instant_ok: (c.instant_ok && t.instant_ok) || (c.instant_fail && e.instant_ok),
                instant_fail: (c.instant_ok && t.instant_fail)
                    || (c.instant_fail && e.instant_fail),
            }
        } else {
            self.fuse(ci.fail, i.ok);
            Facts {
                instant_ok: (c.instant_ok && t.instant_ok) || c.instant_fail,
                instant_fail: c.instant_ok && t.instant_fail,
            }
        };
        Ok(self.done(o, i, facts))
    }

    /// `while (C) {B}`: runs C; ok → runs B, fail → the structure ends ok. B ok → C again;
    /// B fail → the structure ends with a failure.
    pub fn while_do(
        &mut self,
        src: Source,
        cond: TaskNet,
        body: TaskNet,
    ) -> Result<TaskNet, BuildError> {
        self.check(&[&cond, &body])?;
        let mut g = self.structure(src, &[&cond, &body]);
        let (i, ci, bi) = (g.i, cond.iface, body.iface);
        // One glue transition keeps the while's Begin an input only; the loop itself is
        // fusion: cond.ok = body.begin, body.ok = cond.begin, cond.fail = the while's ok,
        // body.fail = its fail; all share Abort and Aborted.
        g.t("start", &[i.begin], &[ci.begin]);
        let (o, iface) = (g.o, g.i);
        self.fuse(ci.ok, bi.begin);
        self.fuse(bi.ok, ci.begin);
        self.fuse(ci.fail, iface.ok);
        self.fuse(bi.fail, iface.fail);
        for c in [ci, bi] {
            self.fuse(c.abort, iface.abort);
            self.fuse(c.aborted, iface.aborted);
        }
        let (c, b) = (cond.facts, body.facts);
        if c.instant_ok && b.instant_ok {
            self.cert
                .findings
                .push(Finding::EventlessLoop { origin: o });
        }
        let facts = Facts {
            instant_ok: c.instant_fail,
            instant_fail: c.instant_ok && b.instant_fail,
        };
        Ok(self.done(o, iface, facts))
    }
}

/// Up to this many branches, parallel-or aborts the other branches in one firing.
pub const BROADCAST_MAX_BRANCHES: usize = 8;

#[derive(Copy, Clone, PartialEq, Eq)]
enum Join {
    Or,
    And,
}

/// Writes one operator's glue into the net.
struct Glue<'n> {
    net: &'n mut Net,
    o: OriginId,
    i: Interface,
}

impl Glue<'_> {
    /// Finishes an empty block: it ends ok at once.
    fn empty(mut self, builder: u64) -> TaskNet {
        let i = self.i;
        self.t("empty", &[i.begin], &[i.ok]);
        TaskNet {
            iface: i,
            origin: self.o,
            builder,
            facts: Facts {
                instant_ok: true,
                instant_fail: false,
            },
        }
    }

    fn place(&mut self, role: &'static str) -> PlaceId {
        self.net.add_place(self.o, LocalName::new(role))
    }
    fn place_i(&mut self, role: &'static str, k: usize) -> PlaceId {
        self.net.add_place(self.o, LocalName::indexed(role, k))
    }
    fn t(&mut self, role: &'static str, pre: &[PlaceId], post: &[PlaceId]) {
        self.net.add_transition(
            self.o,
            LocalName::new(role),
            Trigger::Internal,
            None,
            pre,
            post,
        );
    }
    fn t_i(&mut self, role: &'static str, k: usize, pre: &[PlaceId], post: &[PlaceId]) {
        self.net.add_transition(
            self.o,
            LocalName::indexed(role, k),
            Trigger::Internal,
            None,
            pre,
            post,
        );
    }
    /// The abort handshake for one child: a waiting place `w` (marked together with the
    /// child's Abort) and three transitions that consume exactly what the child left — its
    /// `aborted` acknowledgement, or its ok/fail together with the Abort it never took —
    /// and mark `after`. Returns `w`.
    fn settle(
        &mut self,
        c: &Interface,
        role: &'static str,
        k: Option<usize>,
        after: &[PlaceId],
    ) -> PlaceId {
        let w = match k {
            Some(k) => self.net.add_place(self.o, LocalName::indexed(role, k)),
            None => self.net.add_place(self.o, LocalName::new(role)),
        };
        let parts = settle_roles(role);
        for (part, pre) in [
            (parts[0], [c.aborted, w].as_slice()),
            (parts[1], [c.ok, c.abort, w].as_slice()),
            (parts[2], [c.fail, c.abort, w].as_slice()),
        ] {
            let name = match k {
                Some(k) => LocalName::indexed(part, k),
                None => LocalName::new(part),
            };
            self.net
                .add_transition(self.o, name, Trigger::Internal, None, pre, after);
        }
        w
    }
}

/// The three transition names of each abort handshake, as static strings (no allocation per
/// node in large missions).
fn settle_roles(role: &'static str) -> [&'static str; 3] {
    match role {
        "w" => ["w_acked", "w_late_ok", "w_late_fail"],
        "cancel_catch_ok" => [
            "cancel_catch_ok_acked",
            "cancel_catch_ok_late_ok",
            "cancel_catch_ok_late_fail",
        ],
        "cancel_catch_fail" => [
            "cancel_catch_fail_acked",
            "cancel_catch_fail_late_ok",
            "cancel_catch_fail_late_fail",
        ],
        "abort_try" => [
            "abort_try_acked",
            "abort_try_late_ok",
            "abort_try_late_fail",
        ],
        "abort_w_try" => [
            "abort_w_try_acked",
            "abort_w_try_late_ok",
            "abort_w_try_late_fail",
        ],
        "abort_w_catch" => [
            "abort_w_catch_acked",
            "abort_w_catch_late_ok",
            "abort_w_catch_late_fail",
        ],
        "abort_w_do" => [
            "abort_w_do_acked",
            "abort_w_do_late_ok",
            "abort_w_do_late_fail",
        ],
        _ => ["acked", "late_ok", "late_fail"],
    }
}
