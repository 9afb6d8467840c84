//! A primitive's catalog entry as the code that runs it declares it: its name, kind,
//! subsystem, one line of documentation and its parameters. The catalog file
//! (`catalog/rauvi.toml`, which the compiler reads) is generated from these declarations, so
//! the entries and what the architectures dispatch on come from one list.

use std::fmt::{self, Write};

use crate::Subsystem;

/// A primitive as the catalog describes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimitiveSpec {
    /// Its name as called in MCL (`Goto`).
    pub name: &'static str,
    /// Which task net it gets: `action`, `behaviour`, `command`, `condition`, `timer`,
    /// `constant_ok` or `constant_fail` (the compiler's kinds).
    pub kind: &'static str,
    /// Who executes it.
    pub subsystem: Subsystem,
    /// One line of documentation.
    pub doc: &'static str,
    /// Its parameters in order.
    pub params: &'static [ParamSpec],
}

/// A parameter of a [`PrimitiveSpec`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    /// Its name.
    pub name: &'static str,
    /// Its type.
    pub ty: ParamType,
    /// SI unit, where it matters.
    pub unit: Option<&'static str>,
    /// Smallest accepted value.
    pub min: Option<f64>,
    /// Largest accepted value.
    pub max: Option<f64>,
    /// The value a call that leaves this trailing argument out gets.
    pub default: Option<f64>,
}

/// The type of a [`ParamSpec`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamType {
    /// A real number.
    Number,
    /// A whole number.
    Integer,
    /// Free text; with keys, a list `key=value;…` that has at least these keys, their
    /// values numbers (checked when the mission is compiled).
    Text {
        /// The keys it must have.
        keys: &'static [&'static str],
    },
    /// One of a set of symbols; aliases map other spellings to them.
    Enum {
        /// The symbols.
        values: &'static [&'static str],
        /// Other spellings and the symbol each stands for.
        aliases: &'static [(&'static str, &'static str)],
    },
}

impl ParamType {
    /// `ON` or `OFF`: a switch (the commands `Vehicle`, `Manipulator`, `Lights`, ...).
    pub const ON_OFF: ParamType = ParamType::Enum {
        values: &["ON", "OFF"],
        aliases: &[],
    };
}

impl ParamSpec {
    /// A number parameter without unit or bounds (add them with the builders below).
    pub const fn number(name: &'static str) -> Self {
        Self::of(name, ParamType::Number)
    }

    /// A parameter of type `ty`, without unit, bounds or default.
    pub const fn of(name: &'static str, ty: ParamType) -> Self {
        Self {
            name,
            ty,
            unit: None,
            min: None,
            max: None,
            default: None,
        }
    }

    /// The same, in `unit`.
    pub const fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }

    /// The same, at least `min`.
    pub const fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }

    /// The same, at most `max`.
    pub const fn max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }

    /// The same, `default` when left out.
    pub const fn default(mut self, default: f64) -> Self {
        self.default = Some(default);
        self
    }
}

/// A TOML basic string.
fn quoted(out: &mut String, s: &str) -> fmt::Result {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => write!(out, "\\u{:04X}", u32::from(c))?,
            c => out.push(c),
        }
    }
    out.push('"');
    Ok(())
}

fn list(out: &mut String, items: &[&str]) -> fmt::Result {
    out.push('[');
    for (i, s) in items.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        quoted(out, s)?;
    }
    out.push(']');
    Ok(())
}

impl fmt::Display for ParamSpec {
    /// The parameter as an inline table of the catalog file.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::from("{ name = ");
        quoted(&mut s, self.name)?;
        let ty = match self.ty {
            ParamType::Number => "number",
            ParamType::Integer => "integer",
            ParamType::Text { .. } => "text",
            ParamType::Enum { .. } => "enum",
        };
        write!(s, ", type = \"{ty}\"")?;
        if let Some(u) = self.unit {
            s.push_str(", unit = ");
            quoted(&mut s, u)?;
        }
        for (key, value) in [
            ("min", self.min),
            ("max", self.max),
            ("default", self.default),
        ] {
            if let Some(v) = value {
                write!(s, ", {key} = {v:?}")?;
            }
        }
        match self.ty {
            ParamType::Text { keys } if !keys.is_empty() => {
                s.push_str(", keys = ");
                list(&mut s, keys)?;
            }
            ParamType::Enum { values, aliases } => {
                s.push_str(", values = ");
                list(&mut s, values)?;
                if !aliases.is_empty() {
                    s.push_str(", aliases = {");
                    for (i, (from, to)) in aliases.iter().enumerate() {
                        s.push_str(if i > 0 { ", " } else { " " });
                        write!(s, "{from} = ")?;
                        quoted(&mut s, to)?;
                    }
                    s.push_str(" }");
                }
            }
            _ => {}
        }
        s.push_str(" }");
        f.write_str(&s)
    }
}

impl fmt::Display for PrimitiveSpec {
    /// The entry as a `[[primitive]]` table of the catalog file.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::from("[[primitive]]\nname = ");
        quoted(&mut s, self.name)?;
        s.push_str("\nkind = ");
        quoted(&mut s, self.kind)?;
        let subsystem = match self.subsystem {
            Subsystem::Vehicle => "vehicle",
            Subsystem::Arm => "arm",
            Subsystem::Executive => "executive",
        };
        write!(s, "\nsubsystem = \"{subsystem}\"\ndoc = ")?;
        quoted(&mut s, self.doc)?;
        s.push_str("\nparams = [");
        for (i, p) in self.params.iter().enumerate() {
            if i > 0 {
                s.push_str(", ");
            }
            write!(s, "{p}")?;
        }
        s.push_str("]\n");
        f.write_str(&s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_entry_is_written_as_the_catalog_file_writes_it() {
        const MODE: PrimitiveSpec = PrimitiveSpec {
            name: "Mode",
            kind: "command",
            subsystem: Subsystem::Vehicle,
            doc: "Navigation \"mode\".",
            params: &[ParamSpec::of(
                "mode",
                ParamType::Enum {
                    values: &["DEAD_RECKONING", "USBL"],
                    aliases: &[("DEAD_REACKONING", "DEAD_RECKONING")],
                },
            )],
        };
        assert_eq!(
            MODE.to_string(),
            "[[primitive]]\nname = \"Mode\"\nkind = \"command\"\nsubsystem = \"vehicle\"\n\
             doc = \"Navigation \\\"mode\\\".\"\nparams = [{ name = \"mode\", type = \"enum\", \
             values = [\"DEAD_RECKONING\", \"USBL\"], aliases = { DEAD_REACKONING = \"DEAD_RECKONING\" } }]\n"
        );
        let radius = ParamSpec::number("radius")
            .unit("m")
            .min(0.0)
            .max(100.0)
            .default(2.0);
        assert_eq!(
            radius.to_string(),
            "{ name = \"radius\", type = \"number\", unit = \"m\", min = 0.0, max = 100.0, default = 2.0 }"
        );
        let text = ParamSpec::of(
            "characteristics",
            ParamType::Text {
                keys: &["width", "height"],
            },
        );
        assert_eq!(
            text.to_string(),
            "{ name = \"characteristics\", type = \"text\", keys = [\"width\", \"height\"] }"
        );
    }
}
