//! The versioned JSON form of a net (`docs/net-json.md`): export and validated import.

use std::borrow::Cow;

use serde::{Deserialize, Serialize};

use crate::net::{Interface, LocalName, Net, Origin, OriginId, PlaceId, Task, Trigger};
use mission::Action;

/// The `format` field of every file.
pub const FORMAT: &str = "rauvi-petri-net";
/// The schema version written and the only one read.
pub const VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
struct JsonNet<'a> {
    format: Cow<'a, str>,
    version: u32,
    root: Interface,
    origins: Cow<'a, [Origin]>,
    tasks: Cow<'a, [Task]>,
    places: Vec<JsonPlace>,
    transitions: Vec<JsonTransition>,
    rest: Cow<'a, [PlaceId]>,
    interfaces: Vec<JsonInterface>,
}

#[derive(Serialize, Deserialize)]
struct JsonPlace {
    origin: OriginId,
    name: LocalName,
}

#[derive(Serialize, Deserialize)]
struct JsonTransition {
    origin: OriginId,
    name: LocalName,
    inputs: Vec<PlaceId>,
    outputs: Vec<PlaceId>,
    trigger: Trigger,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    action: Option<Action>,
}

#[derive(Serialize, Deserialize)]
struct JsonInterface {
    origin: OriginId,
    interface: Interface,
}

/// Why a JSON net could not be read.
#[derive(Debug, thiserror::Error)]
pub enum JsonError {
    /// Not JSON, or not this schema.
    #[error("not a rauvi net: {0}")]
    Syntax(#[from] serde_json::Error),
    /// Another format or version.
    #[error("expected format `{FORMAT}` version {VERSION}, found `{0}` version {1}")]
    Version(String, u32),
    /// The net is structurally malformed.
    #[error("malformed net: {0}")]
    Malformed(#[from] crate::net::NetError),
}

/// The net as pretty JSON, with `root` as its top interface.
pub fn to_json(net: &Net, root: &Interface) -> String {
    let j = JsonNet {
        format: FORMAT.into(),
        version: VERSION,
        root: *root,
        origins: Cow::Borrowed(&net.origins),
        tasks: Cow::Borrowed(&net.tasks),
        places: net
            .places
            .iter()
            .map(|p| JsonPlace {
                origin: p.origin,
                name: p.name.clone(),
            })
            .collect(),
        transitions: net
            .transitions()
            .map(|(t, tr)| JsonTransition {
                origin: tr.origin,
                name: tr.name.clone(),
                inputs: net.pre(t).to_vec(),
                outputs: net.post(t).to_vec(),
                trigger: tr.trigger.clone(),
                action: tr.action,
            })
            .collect(),
        rest: Cow::Borrowed(&net.rest),
        interfaces: net
            .interfaces
            .iter()
            .map(|&(origin, interface)| JsonInterface { origin, interface })
            .collect(),
    };
    serde_json::to_string_pretty(&j).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// Reads a net written by [`to_json`] (or by hand), validating ids and arcs.
pub fn from_json(text: &str) -> Result<(Net, Interface), JsonError> {
    let j: JsonNet<'_> = serde_json::from_str(text)?;
    if j.format != FORMAT || j.version != VERSION {
        return Err(JsonError::Version(j.format.into_owned(), j.version));
    }
    let mut net = Net::new();
    for o in j.origins.iter() {
        net.add_origin(o.clone());
    }
    for t in j.tasks.iter() {
        net.add_task(t.clone());
    }
    for p in j.places {
        net.add_place(p.origin, p.name);
    }
    for t in j.transitions {
        net.add_transition(t.origin, t.name, t.trigger, t.action, &t.inputs, &t.outputs);
    }
    for &p in j.rest.iter() {
        net.add_rest_token(p);
    }
    for i in j.interfaces {
        net.record_interface(i.origin, i.interface);
    }
    if !net.interfaces.iter().any(|(_, i)| *i == j.root) {
        let o = net
            .origins
            .iter()
            .position(|o| o.parent.is_none())
            .unwrap_or(0);
        net.record_interface(OriginId(o as u32), j.root);
    }
    net.validate()?;
    if j.root
        .places()
        .iter()
        .any(|p| p.index() >= net.place_count())
    {
        return Err(JsonError::Malformed(crate::net::NetError::BadId(
            "root interface".into(),
        )));
    }
    Ok((net, j.root))
}
