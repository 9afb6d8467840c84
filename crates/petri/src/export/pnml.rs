//! PNML (ISO/IEC 15909-2, 2009 grammar, P/T nets): export, and import of plain P/T nets in
//! the 2009 grammar or the older JARP dialect (`<value>` labels, no `<page>`).

use std::collections::HashMap;
use std::io;

use quick_xml::Reader;
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesText, Event};

use crate::marking::Marking;
use crate::net::{LocalName, Net, Origin, OriginKind, PlaceId, Trigger, Verb};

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
}

#[derive(Default)]
struct Node {
    id: String,
    name: String,
    number: String,
}

/// Reads a P/T net in PNML (2009 grammar or JARP dialect).
pub fn from_pnml(text: &str) -> Result<PnmlNet, PnmlError> {
    let mut r = Reader::from_str(text);
    let mut path: Vec<String> = Vec::new();
    let mut places: Vec<Node> = Vec::new();
    let mut transitions: Vec<Node> = Vec::new();
    let mut arcs: Vec<(String, String, String, String)> = Vec::new();
    let mut net_name = String::from("pnml");
    let mut cur: Option<(String, Node, String, String)> = None;
    let xml_err = |r: &Reader<&[u8]>, e: &dyn std::fmt::Display| PnmlError::Xml {
        pos: r.buffer_position(),
        msg: e.to_string(),
    };
    let mut text_buf = String::new();
    loop {
        let ev = r.read_event().map_err(|e| xml_err(&r, &e))?;
        match ev {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let name = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
                let attr = |k: &str| -> Result<String, PnmlError> {
                    match e.try_get_attribute(k) {
                        Ok(Some(a)) => Ok(a
                            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                            .map_err(|err| PnmlError::Xml {
                                pos: 0,
                                msg: err.to_string(),
                            })?
                            .into_owned()),
                        Ok(None) => Ok(String::new()),
                        Err(err) => Err(PnmlError::Xml {
                            pos: 0,
                            msg: err.to_string(),
                        }),
                    }
                };
                if matches!(name.as_str(), "place" | "transition" | "arc")
                    && !path.iter().any(|p| p == "toolspecific")
                {
                    let node = Node {
                        id: attr("id")?,
                        ..Node::default()
                    };
                    cur = Some((name.clone(), node, attr("source")?, attr("target")?));
                }
                if matches!(ev, Event::Start(_)) {
                    path.push(name);
                    text_buf.clear();
                } else if matches!(name.as_str(), "place" | "transition" | "arc")
                    && !path.iter().any(|p| p == "toolspecific")
                    && let Some((kind, node, s, t)) = cur.take()
                {
                    finish_node(kind, node, s, t, &mut places, &mut transitions, &mut arcs);
                }
            }
            Event::Text(t) => {
                let s = t.decode().map_err(|e| xml_err(&r, &e))?;
                let s = quick_xml::escape::unescape(&s).map_err(|e| xml_err(&r, &e))?;
                text_buf.push_str(&s);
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
                let Some(name) = path.pop() else { break };
                let label_text = name == "text" || name == "value";
                if label_text {
                    let parent = path.last().map(String::as_str).unwrap_or("");
                    let owner = path.iter().rev().nth(1).map(String::as_str).unwrap_or("");
                    let value = text_buf.trim().to_string();
                    if let Some((_, node, _, _)) = cur.as_mut() {
                        match parent {
                            "name" => node.name = value,
                            "initialMarking" | "inscription" => node.number = value,
                            _ => {}
                        }
                    } else if parent == "name" && owner == "net" {
                        net_name = value;
                    }
                }
                if matches!(name.as_str(), "place" | "transition" | "arc")
                    && !path.iter().any(|p| p == "toolspecific")
                    && let Some((kind, node, s, t)) = cur.take()
                {
                    finish_node(kind, node, s, t, &mut places, &mut transitions, &mut arcs);
                }
                text_buf.clear();
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let mut net = Net::new();
    let o = net.add_origin(Origin {
        label: net_name.into(),
        kind: OriginKind::Structure,
        span: None,
        parent: None,
    });
    let mut initial_places = Vec::new();
    let mut pidx: HashMap<String, PlaceId> = HashMap::new();
    for p in &places {
        let name = if p.name.is_empty() {
            p.id.clone()
        } else {
            p.name.clone()
        };
        let id = net.add_place(o, LocalName::new(name));
        pidx.insert(p.id.clone(), id);
        match p.number.as_str() {
            "" | "0" => {}
            "1" => initial_places.push(id),
            n => {
                return Err(PnmlError::Unsupported(format!(
                    "place `{}` has initial marking {n}; only 1-safe nets (0 or 1 token) are accepted",
                    p.id
                )));
            }
        }
    }
    let tidx: HashMap<&str, usize> = transitions
        .iter()
        .enumerate()
        .map(|(k, t)| (t.id.as_str(), k))
        .collect();
    let mut pre: Vec<Vec<PlaceId>> = vec![Vec::new(); transitions.len()];
    let mut post: Vec<Vec<PlaceId>> = vec![Vec::new(); transitions.len()];
    for (id, s, t, w) in &arcs {
        if !(w.is_empty() || w == "1") {
            return Err(PnmlError::Unsupported(format!(
                "arc `{id}` has weight {w}; only weight 1 is accepted"
            )));
        }
        let unknown = |node: &str| PnmlError::UnknownNode {
            arc: id.clone(),
            node: node.to_string(),
        };
        match (
            pidx.get(s),
            tidx.get(t.as_str()),
            tidx.get(s.as_str()),
            pidx.get(t),
        ) {
            (Some(&p), Some(&k), _, _) => pre[k].push(p),
            (_, _, Some(&k), Some(&p)) => post[k].push(p),
            (None, _, None, _) => return Err(unknown(s)),
            _ => return Err(unknown(t)),
        }
    }
    for (k, t) in transitions.iter().enumerate() {
        let name = if t.name.is_empty() {
            t.id.clone()
        } else {
            t.name.clone()
        };
        net.add_transition(
            o,
            LocalName::new(name),
            Trigger::Internal,
            None,
            &pre[k],
            &post[k],
        );
    }
    let mut initial = Marking::empty(net.place_count());
    for p in initial_places {
        initial.insert(p);
    }
    Ok(PnmlNet {
        net,
        initial,
        place_ids: places.into_iter().map(|p| p.id).collect(),
        transition_ids: transitions.into_iter().map(|t| t.id).collect(),
    })
}

fn finish_node(
    kind: String,
    node: Node,
    s: String,
    t: String,
    places: &mut Vec<Node>,
    transitions: &mut Vec<Node>,
    arcs: &mut Vec<(String, String, String, String)>,
) {
    match kind.as_str() {
        "place" => places.push(node),
        "transition" => transitions.push(node),
        _ => arcs.push((node.id, s, t, node.number)),
    }
}
