//! The certificate: what a composition or an import proves ([`Certificate`], how it was
//! earned, its findings), and the sealed [`CertifiedNet`] that carries it — made only by
//! [`NetBuilder::finish`](crate::NetBuilder::finish) or by exhaustive verification in
//! [`CertifiedNet::import`].

use serde::Serialize;

use crate::net::{Interface, Net, OriginId};
use crate::template::Facts;
use crate::verify::{Report, VerifyOptions};

/// A defect found while certifying a composition.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Finding {
    /// A loop whose condition and body may both end ok without waiting for any event: the
    /// player would fire transitions forever without sleeping (a livelock).
    EventlessLoop {
        /// The `while` structure.
        origin: OriginId,
    },
}

/// The certificate of a composition: how it was built and what that proves.
///
/// Only [`NetBuilder::finish`](crate::NetBuilder::finish) and [`CertifiedNet::import`] make one; there is no `Default`
/// and no public constructor, so "proved" cannot be claimed for a net that was not.
#[derive(Clone, Debug, Serialize)]
pub struct Certificate {
    pub(crate) tasks: u32,
    pub(crate) structures: u32,
    pub(crate) templates: Vec<String>,
    pub(crate) findings: Vec<Finding>,
    method: Method,
}

/// How a [`Certificate`] was earned.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Method {
    /// Composed from certified templates by the verified operators.
    Construction,
    /// An imported net, explored exhaustively by [`crate::verify()`].
    Exhaustive {
        /// Reachable markings explored (those of the partial-order reduced graph, unless
        /// the options turned the reduction off).
        states: u64,
    },
}

impl Certificate {
    pub(crate) fn construction() -> Self {
        Self {
            tasks: 0,
            structures: 0,
            templates: Vec::new(),
            findings: Vec::new(),
            method: Method::Construction,
        }
    }
    /// Whether the net is proved deadlock-free, properly terminating, 1-safe and
    /// livelock-free (by construction, or by exhaustive exploration for an import).
    pub fn is_proved(&self) -> bool {
        self.findings.is_empty()
    }
    /// Number of task instances.
    pub fn tasks(&self) -> u32 {
        self.tasks
    }
    /// Number of operator applications.
    pub fn structures(&self) -> u32 {
        self.structures
    }
    /// Names of the certified templates used.
    pub fn templates(&self) -> &[String] {
        &self.templates
    }
    /// Defects found while composing (empty means proved).
    pub fn findings(&self) -> &[Finding] {
        &self.findings
    }
    /// How the certificate was earned.
    pub fn method(&self) -> Method {
        self.method
    }
}

/// A composed net with its root interface and certificate.
///
/// Sealed: the fields are private and the net is reachable only as `&Net`, so a certified
/// net cannot be assembled by hand or edited after it was certified. The only ways to get
/// one are [`NetBuilder::finish`](crate::NetBuilder::finish) and [`CertifiedNet::import`].
#[derive(Clone, Debug)]
pub struct CertifiedNet {
    pub(crate) net: Net,
    pub(crate) interface: Interface,
    pub(crate) certificate: Certificate,
    pub(crate) facts: Facts,
}

impl CertifiedNet {
    /// The net.
    pub fn net(&self) -> &Net {
        &self.net
    }
    /// The root block's interface.
    pub fn interface(&self) -> Interface {
        self.interface
    }
    /// How it was built and what that proves.
    pub fn certificate(&self) -> &Certificate {
        &self.certificate
    }
    /// What is known of the root block.
    pub fn facts(&self) -> Facts {
        self.facts
    }
    /// Whether the net is proved (its certificate has no finding).
    pub fn is_proved(&self) -> bool {
        self.certificate.is_proved()
    }

    /// Certifies a net that was not built here (a JSON or PNML import, a net from another
    /// tool) by exploring it exhaustively: it must pass every property of [`crate::verify()`]
    /// from Begin and from Begin + Abort within `options`' bound. The returned net's
    /// certificate says [`Method::Exhaustive`]. A net that fails, or whose exploration hits
    /// the bound, is refused with the report.
    pub fn import(
        net: Net,
        interface: Interface,
        options: &VerifyOptions,
    ) -> Result<CertifiedNet, ImportError> {
        net.validate()
            .map_err(|e| ImportError::Malformed(e.to_string()))?;
        let report = crate::verify(&net, &interface, options);
        if !report.is_proved() {
            return Err(ImportError::NotProved(Box::new(report)));
        }
        let facts = crate::verify::instant_facts(&net, &interface);
        let mut templates: Vec<String> =
            net.tasks().iter().map(|t| t.template.to_string()).collect();
        templates.sort();
        templates.dedup();
        Ok(CertifiedNet {
            certificate: Certificate {
                tasks: net.tasks().len() as u32,
                structures: 0,
                templates,
                findings: Vec::new(),
                method: Method::Exhaustive {
                    states: report.states() as u64,
                },
            },
            net,
            interface,
            facts,
        })
    }
}

/// Why [`CertifiedNet::import`] refused a net.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The net is not well formed (an arc to a place that does not exist, ...).
    #[error("the net is malformed: {0}")]
    Malformed(String),
    /// Exhaustive verification found a violation or hit its bound.
    #[error("the net is not proved:\n{}", .0.render_violations())]
    NotProved(Box<Report>),
}
