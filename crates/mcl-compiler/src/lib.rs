//! MCL, the Mission Control Language: parser with rustc-style diagnostics, primitive catalog,
//! and the compiler that builds one certified Petri net through `petri`'s verified operators.
//!
//! Architecture invariant: this crate knows nothing about vehicles, transports or the
//! simulator; the catalog is data.

pub mod analysis;
pub mod ast;
mod catalog;
mod compile;
mod diag;
pub mod hmi;
pub mod lexer;
mod parser;

use std::collections::BTreeMap;

pub use catalog::{BUILTIN_TOML, Catalog, CatalogError, Kind, Param, ParamType, Primitive};
pub use compile::{
    Compiled, ParamUse, compile_mission, is_param_name, params_from_table, params_from_toml,
};
pub use diag::{Diagnostic, LineIndex, MAX_ECHOED, MAX_RENDERED, Severity, line_col, render};
pub use parser::{Parsed, parse};

/// Parses and compiles MCL source. On failure, every diagnostic found (errors and warnings).
pub fn compile_source(
    src: &str,
    catalog: &Catalog,
    bindings: &BTreeMap<String, String>,
) -> Result<Compiled, Vec<Diagnostic>> {
    let parsed = parse(src);
    let has_errors = parsed.diagnostics.iter().any(Diagnostic::is_error);
    let mut diags = parsed.diagnostics;
    match (parsed.mission, has_errors) {
        (Some(m), false) => match compile_mission(src, &m, catalog, bindings) {
            Ok(mut c) => {
                diags.append(&mut c.warnings);
                c.warnings = diags;
                Ok(c)
            }
            Err(mut e) => {
                diags.append(&mut e);
                diags.sort_by_key(|d| d.primary.0.start);
                Err(diags)
            }
        },
        (Some(m), true) => {
            // Report semantic errors of the parts that parsed too: they are independent.
            if let Err(mut e) = compile_mission(src, &m, catalog, bindings) {
                e.retain(|d| d.code == "E0202" || d.code == "E0203" || d.code == "E0204");
                diags.append(&mut e);
            }
            diags.sort_by_key(|d| d.primary.0.start);
            Err(diags)
        }
        (None, _) => Err(diags),
    }
}

/// A mission compiled and verified at Rust build time by `mcl_macros::mission!`.
#[derive(Copy, Clone, Debug)]
pub struct Embedded {
    /// The file or `inline mission`.
    pub name: &'static str,
    /// The verified net in the JSON form of `docs/net-json.md`.
    pub json: &'static str,
    /// Number of tasks.
    pub tasks: u32,
    /// Number of structures.
    pub structures: u32,
    /// Template parameters still unbound.
    pub unbound: &'static [&'static str],
}

impl Embedded {
    /// The net and its root interface, without a certificate (to inspect or export it).
    pub fn net(&self) -> Result<(petri::Net, petri::Interface), petri::export::json::JsonError> {
        petri::export::from_json(self.json)
    }

    /// The net with a certificate, to play it: proved by construction when it was built, it is
    /// proved again here by exhaustive verification (`CertifiedNet::import`), since a net read
    /// back from its JSON is trusted only that way. The certificate says so
    /// (`Method::Exhaustive`).
    pub fn certified(&self) -> Result<petri::CertifiedNet, EmbeddedError> {
        let (net, iface) = self.net()?;
        Ok(petri::CertifiedNet::import(
            net,
            iface,
            &petri::VerifyOptions::default(),
        )?)
    }
}

/// Why an [`Embedded`] mission could not be read back.
#[derive(Debug, thiserror::Error)]
pub enum EmbeddedError {
    /// Its JSON does not read back (it was written by another version of rauvi).
    #[error(transparent)]
    Json(#[from] petri::export::json::JsonError),
    /// It is not proved.
    #[error(transparent)]
    Import(#[from] petri::ImportError),
}
