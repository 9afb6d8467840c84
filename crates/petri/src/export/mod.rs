//! Exports of nets for other tools: versioned JSON, PNML, Graphviz DOT, Promela for spin.

pub mod dot;
pub mod json;
pub mod pnml;
pub mod promela;

pub use dot::to_dot;
pub use json::{from_json, to_json};
pub use pnml::{from_pnml, from_pnml_any, to_pnml};
pub use promela::to_promela;
