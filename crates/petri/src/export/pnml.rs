//! PNML (ISO/IEC 15909-2, 2009 grammar, P/T nets): export, and import of plain P/T nets in
//! the 2009 grammar or the older JARP dialect (`<value>` labels, no `<page>`).

use std::collections::HashMap;
use std::io;

use quick_xml::Reader;
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesText, Event};

use crate::marking::Marking;
use crate::net::{LocalName, Net, Origin, OriginKind, PlaceId, TransitionId, Trigger};
use mission::Verb;

/// PNML namespace of the 2009 grammar.
pub const NS: &str = "http://www.pnml.org/version-2009/grammar/pnml";
/// Net type of P/T nets.
pub const PTNET: &str = "http://www.pnml.org/version-2009/grammar/ptnet";

fn text_el<W: io::Write>(w: &mut Writer<W>, outer: &str, text: &str) -> io::Result<()> {
    w.create_element(outer).write_inner_content(|w| {
        w.create_element("text")
            .write_text_content(BytesText::new(text))?;
        Ok(())
    })?;
    Ok(())
}

/// The net as a PNML document, with `initial` as the initial marking. Triggers and actions
/// go in `<toolspecific tool="rauvi">` elements that other tools ignore.
pub fn to_pnml(net: &Net, name: &str, initial: &Marking) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let res: io::Result<()> = (|| {
        w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
        w.create_element("pnml")
            .with_attribute(("xmlns", NS))
            .write_inner_content(|w| {
                w.create_element("net")
                    .with_attributes([("id", "net"), ("type", PTNET)])
                    .write_inner_content(|w| {
                        text_el(w, "name", name)?;
                        w.create_element("page")
                            .with_attribute(("id", "page"))
                            .write_inner_content(|w| {
                                for (p, _) in net.places() {
                                    let id = format!("p{}", p.0);
                                    w.create_element("place")
                                        .with_attribute(("id", id.as_str()))
                                        .write_inner_content(|w| {
                                            text_el(w, "name", &net.place_name(p))?;
                                            if initial.contains(p) {
                                                text_el(w, "initialMarking", "1")?;
                                            }
                                            Ok(())
                                        })?;
                                }
                                for (t, tr) in net.transitions() {
                                    let id = format!("t{}", t.0);
                                    w.create_element("transition")
                                        .with_attribute(("id", id.as_str()))
                                        .write_inner_content(|w| {
                                            let o = net.origin(tr.origin);
                                            text_el(
                                                w,
                                                "name",
                                                &format!("{}.{}", o.label, tr.name),
                                            )?;
                                            if tr.trigger.is_event() || tr.action.is_some() {
                                                w.create_element("toolspecific")
                                                    .with_attributes([
                                                        ("tool", "rauvi"),
                                                        ("version", "1"),
                                                    ])
                                                    .write_inner_content(|w| {
                                                        if let Trigger::Event { task, event } =
                                                            &tr.trigger
                                                        {
                                                            let task = task.0.to_string();
                                                            w.create_element("event")
                                                                .with_attributes([
                                                                    ("task", task.as_str()),
                                                                    ("name", event.as_ref()),
                                                                ])
                                                                .write_empty()?;
                                                        }
                                                        if let Some(a) = tr.action {
                                                            let verb = match a.verb {
                                                                Verb::Enable => "enable",
                                                                Verb::Disable => "disable",
                                                                Verb::Execute => "execute",
                                                            };
                                                            let task = a.task.0.to_string();
                                                            let prim = &*net.task(a.task).primitive;
                                                            w.create_element("action")
                                                                .with_attributes([
                                                                    ("task", task.as_str()),
                                                                    ("verb", verb),
                                                                    ("primitive", prim),
                                                                ])
                                                                .write_empty()?;
                                                        }
                                                        Ok(())
                                                    })?;
                                            }
                                            Ok(())
                                        })?;
                                }
                                let mut k = 0usize;
                                for (t, _) in net.transitions() {
                                    for (src, dst) in
                                        net.pre(t)
                                            .iter()
                                            .map(|p| (format!("p{}", p.0), format!("t{}", t.0)))
                                            .chain(net.post(t).iter().map(|p| {
                                                (format!("t{}", t.0), format!("p{}", p.0))
                                            }))
                                    {
                                        let id = format!("a{k}");
                                        k += 1;
                                        w.create_element("arc")
                                            .with_attributes([
                                                ("id", id.as_str()),
                                                ("source", src.as_str()),
                                                ("target", dst.as_str()),
                                            ])
                                            .write_empty()?;
                                    }
                                }
                                Ok(())
                            })?;
                        Ok(())
                    })?;
                Ok(())
            })?;
        Ok(())
    })();
    match res {
        Ok(()) => String::from_utf8(w.into_inner()).unwrap_or_default(),
        Err(e) => format!("<!-- write error: {e} -->"),
    }
}

/// A P/T net read from PNML: one origin named after the net, places and transitions named
/// as in the file.
#[derive(Debug, Clone)]
pub struct PnmlNet {
    /// The net.
    pub net: Net,
    /// Its initial marking.
    pub initial: Marking,
    /// Place ids of the file, in place order.
    pub place_ids: Vec<String>,
    /// Transition ids of the file, in transition order.
    pub transition_ids: Vec<String>,
    /// What of the file goes beyond a 1-safe net (only [`from_pnml_any`] accepts it).
    pub beyond_one: Vec<BeyondOne>,
}

/// Something of a P/T net that a 1-safe net cannot hold, as [`from_pnml_any`] imports it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BeyondOne {
    /// A place marked with more than one token initially (imported with one): the net is not
    /// 1-safe from its initial marking.
    Marked {
        /// The place.
        place: PlaceId,
        /// Its tokens in the file.
        tokens: u64,
    },
    /// A transition that takes `weight` tokens from a place (an arc of weight above 1, or
    /// several arcs): in a 1-safe marking it is never enabled. Imported as an arc of weight
    /// 1 and an input place `never` that is never marked.
    Takes {
        /// The transition.
        transition: TransitionId,
        /// The place.
        place: PlaceId,
        /// The weight.
        weight: u64,
        /// The input place added.
        never: PlaceId,
    },
    /// A transition that puts `weight` tokens on a place: every firing of it breaks
    /// 1-safety. Imported as an arc of weight 1 and an output place `second` that is marked
    /// from the start (so that the explorer reports the firing as unsafe, on `second`).
    Puts {
        /// The transition.
        transition: TransitionId,
        /// The place.
        place: PlaceId,
        /// The weight.
        weight: u64,
        /// The output place added.
        second: PlaceId,
    },
}

/// Why a PNML document could not be read.
#[derive(Debug, thiserror::Error)]
pub enum PnmlError {
    /// Not well-formed XML.
    #[error("XML error at byte {pos}: {msg}")]
    Xml {
        /// Byte offset.
        pos: u64,
        /// What the parser said.
        msg: String,
    },
    /// Not a PNML document, or one cut short.
    #[error("{0}")]
    Structure(String),
    /// Something the importer does not accept, e.g. an arc weight above 1.
    #[error("{0}")]
    Unsupported(String),
    /// A reference to an unknown node.
    #[error("arc `{arc}` refers to unknown node `{node}`")]
    UnknownNode {
        /// The arc id.
        arc: String,
        /// The missing node id.
        node: String,
    },
    /// The net read does not pass `Net::validate`.
    #[error("the net read is malformed: {0}")]
    Invalid(String),
}

/// What a node element is.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Kind {
    Place,
    Transition,
    Arc,
    /// `<referencePlace>` / `<referenceTransition>`: stands for the node its `ref` names
    /// (on another page).
    Reference,
}

#[derive(Debug)]
struct Node {
    kind: Kind,
    id: String,
    name: String,
    /// The initial marking or the inscription, as written.
    number: String,
    /// Arcs: source and target; references: `ref` in `source`.
    source: String,
    target: String,
}

/// Net types the importer reads as P/T nets: the 2009 grammar's, the older PNTD's, JARP's.
fn is_pt(net_type: &str) -> bool {
    net_type.is_empty()
        || net_type == PTNET
        || net_type.ends_with("/ptnet")
        || net_type.ends_with("/ptNetb")
        || net_type.eq_ignore_ascii_case("P/T net")
}

/// Reads a P/T net in PNML (2009 grammar, as the Model Checking Contest publishes it, with
/// `<page>`s and reference nodes; or the older JARP dialect with `<value>` labels).
///
/// Refused, with where and why: a document that is not PNML (empty, not XML, no `<pnml>` or
/// no `<net>`) or is cut short, a net type other than P/T, several nets, duplicate ids,
/// markings and weights that are not numbers, weights above 1, two arcs between the same
/// pair of nodes, a transition without an input place (enabled in every marking), and a net
/// that does not pass [`Net::validate`].
pub fn from_pnml(text: &str) -> Result<PnmlNet, PnmlError> {
    read(text, false)
}

/// Reads any P/T net as [`from_pnml`] does, but accepts initial markings and arc weights
/// above 1 (several arcs between the same nodes add up), listed in
/// [`PnmlNet::beyond_one`] and imported so that the explorer reports the net as not 1-safe
/// where it is not (see [`BeyondOne`]).
pub fn from_pnml_any(text: &str) -> Result<PnmlNet, PnmlError> {
    read(text, true)
}

fn read(text: &str, any: bool) -> Result<PnmlNet, PnmlError> {
    let mut r = Reader::from_str(text);
    r.config_mut().check_end_names = true;
    let xml_err = |r: &Reader<&[u8]>, e: &dyn std::fmt::Display| PnmlError::Xml {
        pos: r.buffer_position(),
        msg: e.to_string(),
    };
    // Open elements, and how many of them are `<toolspecific>` (whose content is ignored).
    let mut stack: Vec<String> = Vec::new();
    let mut in_tool = 0usize;
    let mut nodes: Vec<Node> = Vec::new();
    // Index in `nodes` of the node element being read.
    let mut cur: Option<usize> = None;
    let mut cur_depth = 0usize;
    let mut seen_pnml = false;
    let mut nets = 0usize;
    let mut net_name = String::from("pnml");
    let mut text_buf = String::new();
    loop {
        let pos = r.buffer_position();
        let ev = r.read_event().map_err(|e| xml_err(&r, &e))?;
        match ev {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let name = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
                let attr = |k: &str| -> Result<String, PnmlError> {
                    match e.try_get_attribute(k) {
                        Ok(Some(a)) => Ok(a
                            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                            .map_err(|err| PnmlError::Xml {
                                pos,
                                msg: err.to_string(),
                            })?
                            .into_owned()),
                        Ok(None) => Ok(String::new()),
                        Err(err) => Err(PnmlError::Xml {
                            pos,
                            msg: err.to_string(),
                        }),
                    }
                };
                if stack.is_empty() {
                    if name != "pnml" || seen_pnml {
                        return Err(PnmlError::Structure(format!(
                            "not a PNML document: the root element is <{name}>, not <pnml>"
                        )));
                    }
                    seen_pnml = true;
                }
                if in_tool == 0 {
                    match name.as_str() {
                        "net" => {
                            nets += 1;
                            if nets > 1 {
                                return Err(PnmlError::Unsupported(
                                    "the document has more than one <net>; give one net per file"
                                        .into(),
                                ));
                            }
                            let t = attr("type")?;
                            if !is_pt(&t) {
                                return Err(PnmlError::Unsupported(format!(
                                    "net type `{t}` is not a P/T net ({PTNET})"
                                )));
                            }
                        }
                        "place"
                        | "transition"
                        | "arc"
                        | "referencePlace"
                        | "referenceTransition"
                            if cur.is_none() =>
                        {
                            let kind = match name.as_str() {
                                "place" => Kind::Place,
                                "transition" => Kind::Transition,
                                "arc" => Kind::Arc,
                                _ => Kind::Reference,
                            };
                            let (source, target) = match kind {
                                Kind::Arc => (attr("source")?, attr("target")?),
                                Kind::Reference => (attr("ref")?, String::new()),
                                _ => (String::new(), String::new()),
                            };
                            nodes.push(Node {
                                kind,
                                id: attr("id")?,
                                name: String::new(),
                                number: String::new(),
                                source,
                                target,
                            });
                            cur = Some(nodes.len() - 1);
                            cur_depth = stack.len();
                        }
                        _ => {}
                    }
                }
                if matches!(ev, Event::Start(_)) {
                    in_tool += usize::from(name == "toolspecific");
                    stack.push(name);
                    text_buf.clear();
                } else if cur.is_some() && cur_depth == stack.len() {
                    cur = None;
                }
            }
            Event::Text(t) => {
                let s = t.decode().map_err(|e| xml_err(&r, &e))?;
                let s = quick_xml::escape::unescape(&s).map_err(|e| xml_err(&r, &e))?;
                text_buf.push_str(&s);
            }
            Event::CData(c) => {
                text_buf.push_str(&String::from_utf8_lossy(&c));
            }
            Event::GeneralRef(g) => {
                if let Ok(Some(c)) = g.resolve_char_ref() {
                    text_buf.push(c);
                } else {
                    let name = g.decode().map_err(|e| xml_err(&r, &e))?;
                    let ent = format!("&{name};");
                    let s = quick_xml::escape::unescape(&ent).map_err(|e| xml_err(&r, &e))?;
                    text_buf.push_str(&s);
                }
            }
            Event::End(_) => {
                let Some(name) = stack.pop() else {
                    return Err(PnmlError::Structure(format!(
                        "an end tag without a start tag at byte {pos}"
                    )));
                };
                in_tool -= usize::from(name == "toolspecific");
                if in_tool == 0 && (name == "text" || name == "value") {
                    let parent = stack.last().map(String::as_str).unwrap_or("");
                    let owner = stack.iter().rev().nth(1).map(String::as_str).unwrap_or("");
                    let value = text_buf.trim().to_string();
                    if let Some(k) = cur {
                        match parent {
                            "name" => nodes[k].name = value,
                            "initialMarking" | "inscription" => nodes[k].number = value,
                            _ => {}
                        }
                    } else if parent == "name" && owner == "net" {
                        net_name = value;
                    }
                }
                if cur.is_some() && cur_depth == stack.len() {
                    cur = None;
                }
                text_buf.clear();
            }
            Event::Eof => {
                if let Some(open) = stack.last() {
                    return Err(PnmlError::Structure(format!(
                        "the document ends inside <{open}> at byte {pos}: it was cut short"
                    )));
                }
                break;
            }
            _ => {}
        }
    }
    if !seen_pnml {
        return Err(PnmlError::Structure(
            "not a PNML document: there is no <pnml> element (the file is empty or not XML)".into(),
        ));
    }
    if nets == 0 {
        return Err(PnmlError::Structure(
            "the PNML document has no <net>".into(),
        ));
    }
    build(net_name, nodes, any)
}

/// The net of the nodes read (`any`: weights and markings above 1 accepted).
fn build(net_name: String, nodes: Vec<Node>, any: bool) -> Result<PnmlNet, PnmlError> {
    let mut ids: HashMap<&str, usize> = HashMap::new();
    for (k, n) in nodes.iter().enumerate() {
        if n.id.is_empty() {
            return Err(PnmlError::Structure(format!(
                "a <{}> has no id",
                match n.kind {
                    Kind::Place => "place",
                    Kind::Transition => "transition",
                    Kind::Arc => "arc",
                    Kind::Reference => "reference node",
                }
            )));
        }
        if ids.insert(n.id.as_str(), k).is_some() {
            return Err(PnmlError::Structure(format!("id `{}` is used twice", n.id)));
        }
    }
    // A reference stands for what its `ref` names, through other references.
    let resolve = |id: &str, arc: &str| -> Result<usize, PnmlError> {
        let mut k = *ids.get(id).ok_or_else(|| PnmlError::UnknownNode {
            arc: arc.into(),
            node: id.into(),
        })?;
        for _ in 0..=nodes.len() {
            if nodes[k].kind != Kind::Reference {
                return Ok(k);
            }
            let target = &nodes[k].source;
            k = *ids
                .get(target.as_str())
                .ok_or_else(|| PnmlError::UnknownNode {
                    arc: arc.into(),
                    node: target.clone(),
                })?;
        }
        Err(PnmlError::Structure(format!(
            "reference `{id}` refers to itself through other references"
        )))
    };
    let mut net = Net::new();
    let o = net.add_origin(Origin {
        label: net_name.into(),
        kind: OriginKind::Structure,
        span: None,
        parent: None,
    });
    let label = |n: &Node| {
        if n.name.is_empty() {
            n.id.clone()
        } else {
            n.name.clone()
        }
    };
    let number = |n: &Node, what: &str| -> Result<u64, PnmlError> {
        match n.number.as_str() {
            "" => Ok(u64::from(n.kind == Kind::Arc)),
            s => s.parse().map_err(|_| {
                PnmlError::Structure(format!("{what} of `{}` is `{s}`, not a number", n.id))
            }),
        }
    };
    let mut place_of: HashMap<usize, PlaceId> = HashMap::new();
    let mut initial_places = Vec::new();
    let mut place_ids = Vec::new();
    let mut beyond_one = Vec::new();
    for (k, n) in nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.kind == Kind::Place)
    {
        let id = net.add_place(o, LocalName::new(label(n)));
        place_of.insert(k, id);
        place_ids.push(n.id.clone());
        match number(n, "the initial marking")? {
            0 => {}
            1 => initial_places.push(id),
            m if any => {
                initial_places.push(id);
                beyond_one.push(BeyondOne::Marked {
                    place: id,
                    tokens: m,
                });
            }
            m => {
                return Err(PnmlError::Unsupported(format!(
                    "place `{}` has initial marking {m}; only 1-safe nets (0 or 1 token) are accepted",
                    n.id
                )));
            }
        }
    }
    let transitions: Vec<usize> = (0..nodes.len())
        .filter(|&k| nodes[k].kind == Kind::Transition)
        .collect();
    let index_of: HashMap<usize, usize> = transitions
        .iter()
        .enumerate()
        .map(|(i, &k)| (k, i))
        .collect();
    let mut pre: Vec<Vec<PlaceId>> = vec![Vec::new(); transitions.len()];
    let mut post: Vec<Vec<PlaceId>> = vec![Vec::new(); transitions.len()];
    // (source, target) → (first arc's id, weight so far).
    let mut joined: HashMap<(usize, usize), (&str, u64)> = HashMap::new();
    // Arcs of weight above 1, in file order: (transition index, place, weight, input?).
    let mut heavy: Vec<(usize, PlaceId, u64, bool)> = Vec::new();
    for n in nodes.iter().filter(|n| n.kind == Kind::Arc) {
        let w = number(n, "the inscription")?;
        if w != 1 && !any {
            return Err(PnmlError::Unsupported(format!(
                "arc `{}` has weight {w}; only weight 1 is accepted",
                n.id
            )));
        }
        let (s, t) = (resolve(&n.source, &n.id)?, resolve(&n.target, &n.id)?);
        let entry = joined.entry((s, t)).or_insert((n.id.as_str(), 0));
        if entry.1 > 0 && !any {
            return Err(PnmlError::Unsupported(format!(
                "arcs `{}` and `{}` both join `{}` to `{}` (a weight of 2); only weight 1 is accepted",
                entry.0, n.id, nodes[s].id, nodes[t].id
            )));
        }
        let first = entry.1 == 0;
        entry.1 += w;
        let total = entry.1;
        let (place, i, input) = match (
            place_of.get(&s),
            index_of.get(&t),
            index_of.get(&s),
            place_of.get(&t),
        ) {
            (Some(&p), Some(&i), _, _) => (p, i, true),
            (_, _, Some(&i), Some(&p)) => (p, i, false),
            _ => {
                return Err(PnmlError::Structure(format!(
                    "arc `{}` joins `{}` to `{}`: an arc joins a place and a transition",
                    n.id, nodes[s].id, nodes[t].id
                )));
            }
        };
        if first && w > 0 {
            match input {
                true => pre[i].push(place),
                false => post[i].push(place),
            }
        }
        if total > 1 {
            match heavy
                .iter_mut()
                .find(|h| (h.0, h.1, h.3) == (i, place, input))
            {
                Some(h) => h.2 = total,
                None => heavy.push((i, place, total, input)),
            }
        }
    }
    // The places that stand for what a 1-safe net cannot hold (see `BeyondOne`).
    for &(i, place, weight, input) in &heavy {
        let (what, id) = match input {
            true => (
                "needs",
                format!("{}#needs{weight}", place_ids[place.index()]),
            ),
            false => ("puts", format!("{}#puts{weight}", place_ids[place.index()])),
        };
        let name = format!(
            "{} ({what} {weight} tokens: `{}`)",
            net.place(place).name.role,
            nodes[transitions[i]].id
        );
        let extra = net.add_place(o, LocalName::new(name));
        place_ids.push(id);
        let transition = TransitionId(i as u32);
        if input {
            pre[i].push(extra);
            beyond_one.push(BeyondOne::Takes {
                transition,
                place,
                weight,
                never: extra,
            });
        } else {
            post[i].push(extra);
            initial_places.push(extra);
            beyond_one.push(BeyondOne::Puts {
                transition,
                place,
                weight,
                second: extra,
            });
        }
    }
    let mut transition_ids = Vec::new();
    for (i, &k) in transitions.iter().enumerate() {
        if pre[i].is_empty() {
            return Err(PnmlError::Unsupported(format!(
                "transition `{}` has no input place: it would be enabled in every marking, \
                 which the verifier does not accept",
                nodes[k].id
            )));
        }
        net.add_transition(
            o,
            LocalName::new(label(&nodes[k])),
            Trigger::Internal,
            None,
            &pre[i],
            &post[i],
        );
        transition_ids.push(nodes[k].id.clone());
    }
    net.validate()
        .map_err(|e| PnmlError::Invalid(e.to_string()))?;
    let mut initial = Marking::empty(net.place_count());
    for p in initial_places {
        initial.insert(p);
    }
    Ok(PnmlNet {
        net,
        initial,
        place_ids,
        transition_ids,
        beyond_one,
    })
}
