//! The primitive catalog: names, parameters (types, units, ranges), kinds (which task net)
//! and subsystems. One TOML file drives the compiler and the AAL.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::sync::Arc;

use mission::Subsystem;
use petri::{CertifiedTemplate, PrimitiveKind};
use serde::{Deserialize, Serialize};

/// The catalog shipped with rauvi (`catalog/rauvi.toml`).
pub const BUILTIN_TOML: &str = include_str!("../../../catalog/rauvi.toml");

/// The type of a parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "type")]
pub enum ParamType {
    /// A real number.
    Number,
    /// A whole number.
    Integer,
    /// Free text.
    Text,
    /// One of a set of symbols; aliases map other spellings to them.
    Enum {
        /// The symbols.
        values: Vec<String>,
        /// Accepted other spellings.
        aliases: BTreeMap<String, String>,
    },
}

impl ParamType {
    /// How the type is named in messages.
    pub fn describe(&self) -> String {
        match self {
            ParamType::Number => "a number".into(),
            ParamType::Integer => "a whole number".into(),
            ParamType::Text => "a string".into(),
            ParamType::Enum { values, .. } => format!("one of {}", values.join(", ")),
        }
    }
}

/// A parameter of a primitive.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Param {
    /// Its name.
    pub name: String,
    /// Its type.
    #[serde(flatten)]
    pub ty: ParamType,
    /// SI unit, where it matters.
    pub unit: Option<String>,
    /// Smallest accepted value.
    pub min: Option<f64>,
    /// Largest accepted value.
    pub max: Option<f64>,
    /// The value a call that leaves this (trailing) argument out gets.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub default: Option<mission::Arg>,
    /// A text that is a list `key=value;key=value` (the HMI's characterisations) with at
    /// least these keys, their values numbers: checked when the mission is compiled, not
    /// when it runs.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub keys: Vec<String>,
}

impl Param {
    /// Checks a text argument against [`Param::keys`]; the error says what is wrong.
    pub fn check_text(&self, text: &str) -> Result<(), String> {
        if self.keys.is_empty() {
            return Ok(());
        }
        let mut seen = Vec::new();
        for part in text.split(';').filter(|p| !p.trim().is_empty()) {
            let Some((k, v)) = part.split_once('=') else {
                return Err(format!("`{part}` is not key=value"));
            };
            let k = k.trim();
            // The keys it needs are numbers; others (the HMI's grasp points) pass.
            let number = v
                .trim()
                .replace(',', ".")
                .parse::<f64>()
                .is_ok_and(f64::is_finite);
            if self.keys.iter().any(|n| n == k) && !number {
                return Err(format!("`{k}` = `{}` is not a number", v.trim()));
            }
            seen.push(k.to_owned());
        }
        let missing: Vec<&str> = self
            .keys
            .iter()
            .filter(|k| !seen.contains(k))
            .map(String::as_str)
            .collect();
        if missing.is_empty() {
            Ok(())
        } else {
            Err(format!("no {}", missing.join(", ")))
        }
    }

    /// `key=…;key=…` for the keys it needs.
    pub fn text_form(&self) -> String {
        self.keys
            .iter()
            .map(|k| format!("{k}=…"))
            .collect::<Vec<_>>()
            .join(";")
    }
}

impl Param {
    /// `x: number [m]`.
    pub fn signature(&self) -> String {
        let ty = match &self.ty {
            ParamType::Number => "number".to_string(),
            ParamType::Integer => "integer".to_string(),
            ParamType::Text => "text".to_string(),
            ParamType::Enum { values, .. } => values.join("|"),
        };
        let s = match &self.unit {
            Some(u) => format!("{}: {ty} [{u}]", self.name),
            None => format!("{}: {ty}", self.name),
        };
        match &self.default {
            Some(mission::Arg::Text(t)) => format!("{s} = {t:?}"),
            Some(d) => format!("{s} = {d}"),
            None => s,
        }
    }
}

/// A task net kind: built in, or a user template from the catalog.
#[derive(Clone, Debug)]
pub enum Kind {
    /// One of the built-in kinds.
    Builtin(PrimitiveKind),
    /// A user-defined, certified template.
    Custom(Arc<CertifiedTemplate>),
}

impl Kind {
    /// The kind's name.
    pub fn name(&self) -> String {
        match self {
            Kind::Builtin(k) => k.name().to_string(),
            Kind::Custom(t) => t.template().name.clone(),
        }
    }
}

/// A primitive.
#[derive(Clone, Debug)]
pub struct Primitive {
    /// Its name as called in MCL.
    pub name: Arc<str>,
    /// Its task net kind.
    pub kind: Kind,
    /// Who executes it.
    pub subsystem: Subsystem,
    /// One line of documentation.
    pub doc: String,
    /// Its parameters in order.
    pub params: Vec<Param>,
}

impl Primitive {
    /// `Goto(x: number [m], y: number [m])`.
    pub fn signature(&self) -> String {
        let ps: Vec<String> = self.params.iter().map(Param::signature).collect();
        format!("{}({})", self.name, ps.join(", "))
    }
}

/// Why a catalog could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum CatalogError {
    /// Not valid TOML or not this schema.
    #[error("catalog {file}: {message}")]
    Syntax {
        /// Which file.
        file: String,
        /// What the TOML reader said.
        message: String,
    },
    /// An entry is wrong.
    #[error("catalog {file}: primitive `{primitive}`: {message}")]
    Entry {
        /// Which file.
        file: String,
        /// Which primitive or template.
        primitive: String,
        /// What is wrong.
        message: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCatalog {
    version: u32,
    #[serde(default)]
    primitive: Vec<RawPrimitive>,
    #[serde(default)]
    template: Vec<RawTemplate>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPrimitive {
    name: String,
    kind: String,
    subsystem: Subsystem,
    #[serde(default)]
    doc: String,
    #[serde(default)]
    params: Vec<RawParam>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParam {
    name: String,
    #[serde(rename = "type")]
    ty: String,
    unit: Option<String>,
    min: Option<f64>,
    max: Option<f64>,
    #[serde(default)]
    values: Vec<String>,
    #[serde(default)]
    aliases: BTreeMap<String, String>,
    default: Option<toml::Value>,
    #[serde(default)]
    keys: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTemplate {
    name: String,
    file: String,
}

/// The set of primitives a mission may use.
#[derive(Clone, Debug, Default)]
pub struct Catalog {
    primitives: Vec<Primitive>,
    by_name: HashMap<String, usize>,
}

impl Catalog {
    /// The catalog shipped with rauvi.
    pub fn builtin() -> Result<Catalog, CatalogError> {
        let mut c = Catalog::default();
        c.merge_toml(BUILTIN_TOML, "<builtin catalog>", None)?;
        Ok(c)
    }

    /// Adds (or replaces) the entries of a TOML catalog. `base` is where template files are
    /// looked up.
    pub fn merge_toml(
        &mut self,
        text: &str,
        file: &str,
        base: Option<&Path>,
    ) -> Result<(), CatalogError> {
        let raw: RawCatalog = toml::from_str(text).map_err(|e| CatalogError::Syntax {
            file: file.into(),
            message: e.to_string(),
        })?;
        let entry = |primitive: &str, message: String| CatalogError::Entry {
            file: file.into(),
            primitive: primitive.into(),
            message,
        };
        if raw.version != 1 {
            return Err(CatalogError::Syntax {
                file: file.into(),
                message: format!("version {} is not supported (expected 1)", raw.version),
            });
        }
        let mut custom: HashMap<String, Arc<CertifiedTemplate>> = HashMap::new();
        for t in raw.template {
            let path = base
                .map(|b| b.join(&t.file))
                .unwrap_or_else(|| t.file.clone().into());
            let json = std::fs::read_to_string(&path).map_err(|e| {
                entry(
                    &t.name,
                    format!("cannot read template file {}: {e}", path.display()),
                )
            })?;
            let (net, iface) = petri::export::from_json(&json)
                .map_err(|e| entry(&t.name, format!("template file {}: {e}", path.display())))?;
            let template = petri::Template {
                name: t.name.clone(),
                net,
                interface: iface,
            };
            let cert = template
                .certify()
                .map_err(|e| entry(&t.name, e.to_string()))?;
            custom.insert(t.name, Arc::new(cert));
        }
        for p in raw.primitive {
            let kind = match PrimitiveKind::ALL.iter().find(|k| k.name() == p.kind) {
                Some(k) => Kind::Builtin(*k),
                None => match custom.get(&p.kind) {
                    Some(t) => Kind::Custom(t.clone()),
                    None => {
                        return Err(entry(
                            &p.name,
                            format!(
                                "unknown kind `{}` (built-in kinds: action, behaviour, command, condition, timer, constant_ok, constant_fail; or a [[template]] of this file)",
                                p.kind
                            ),
                        ));
                    }
                },
            };
            if !valid_name(&p.name) {
                return Err(entry(
                    &p.name,
                    "a primitive name is a letter followed by letters, digits or `_`".into(),
                ));
            }
            let mut params = Vec::new();
            for q in p.params {
                let ty = match q.ty.as_str() {
                    "number" => ParamType::Number,
                    "integer" => ParamType::Integer,
                    "text" => ParamType::Text,
                    "enum" => {
                        if q.values.is_empty() {
                            return Err(entry(
                                &p.name,
                                format!("parameter `{}` is an enum without values", q.name),
                            ));
                        }
                        for (a, v) in &q.aliases {
                            if !q.values.contains(v) {
                                return Err(entry(
                                    &p.name,
                                    format!(
                                        "parameter `{}`: alias `{a}` maps to `{v}`, which is not one of its values",
                                        q.name
                                    ),
                                ));
                            }
                        }
                        ParamType::Enum {
                            values: q.values,
                            aliases: q.aliases,
                        }
                    }
                    other => {
                        return Err(entry(
                            &p.name,
                            format!(
                                "parameter `{}` has unknown type `{other}` (number, integer, text, enum)",
                                q.name
                            ),
                        ));
                    }
                };
                if let (Some(a), Some(b)) = (q.min, q.max)
                    && a > b
                {
                    return Err(entry(
                        &p.name,
                        format!("parameter `{}` has min {a} above max {b}", q.name),
                    ));
                }
                let default = match q.default {
                    None => {
                        if params.iter().any(|p: &Param| p.default.is_some()) {
                            return Err(entry(
                                &p.name,
                                format!(
                                    "parameter `{}` has no default but one before it has: defaults are for trailing parameters",
                                    q.name
                                ),
                            ));
                        }
                        None
                    }
                    Some(v) => Some(default_value(&v, &ty, q.min, q.max).map_err(|why| {
                        entry(
                            &p.name,
                            format!("parameter `{}`: default {v}: {why}", q.name),
                        )
                    })?),
                };
                if !q.keys.is_empty() && !matches!(ty, ParamType::Text) {
                    return Err(entry(
                        &p.name,
                        format!("parameter `{}`: keys are for text parameters", q.name),
                    ));
                }
                params.push(Param {
                    name: q.name,
                    ty,
                    unit: q.unit,
                    min: q.min,
                    max: q.max,
                    default,
                    keys: q.keys,
                });
            }
            let prim = Primitive {
                name: p.name.as_str().into(),
                kind,
                subsystem: p.subsystem,
                doc: p.doc,
                params,
            };
            match self.by_name.get(&p.name) {
                Some(&i) => self.primitives[i] = prim,
                None => {
                    self.by_name.insert(p.name, self.primitives.len());
                    self.primitives.push(prim);
                }
            }
        }
        Ok(())
    }

    /// Looks a primitive up by name.
    pub fn get(&self, name: &str) -> Option<&Primitive> {
        self.by_name.get(name).map(|&i| &self.primitives[i])
    }

    /// All primitives.
    pub fn primitives(&self) -> &[Primitive] {
        &self.primitives
    }

    /// Names close to `name`, best first (for "did you mean").
    pub fn similar(&self, name: &str) -> Vec<&str> {
        let lower = name.to_lowercase();
        let mut scored: Vec<(f64, &str)> = self
            .primitives
            .iter()
            .map(|p| {
                (
                    strsim::jaro_winkler(&lower, &p.name.to_lowercase()),
                    &*p.name,
                )
            })
            .filter(|(s, _)| *s > 0.8)
            .collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        scored.into_iter().take(3).map(|(_, n)| n).collect()
    }
}

/// A parameter's default from the catalog, checked against its type and range.
fn default_value(
    v: &toml::Value,
    ty: &ParamType,
    min: Option<f64>,
    max: Option<f64>,
) -> Result<mission::Arg, String> {
    use mission::Arg;
    let number = match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    match (ty, number, v) {
        (ParamType::Number | ParamType::Integer, Some(x), _) => {
            if !x.is_finite() {
                return Err("not a finite number".into());
            }
            if matches!(ty, ParamType::Integer) && x.fract() != 0.0 {
                return Err("not an integer".into());
            }
            if min.is_some_and(|m| x < m) || max.is_some_and(|m| x > m) {
                return Err("out of the parameter's range".into());
            }
            Ok(Arg::Number(x))
        }
        (ParamType::Text, _, toml::Value::String(t)) => Ok(Arg::Text(t.clone())),
        (ParamType::Enum { values, aliases }, _, toml::Value::String(t)) => {
            match aliases.get(t).or_else(|| values.iter().find(|v| *v == t)) {
                Some(v) => Ok(Arg::Symbol(v.clone())),
                None => Err(format!("not one of {}", values.join(", "))),
            }
        }
        _ => Err(format!("not {}", ty.describe())),
    }
}

fn valid_name(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_alphabetic())
        && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
}
