//! `--zenoh-*`: the options that join a node's host to the others through a Zenoh gateway
//! (`gateway`), and the lines that say what the gateway measured.

use std::path::PathBuf;

use crate::{Exit, Fail};

/// How a node joins the other hosts (none of these: it stays on its own host).
#[derive(clap::Args, Clone, Debug)]
pub struct ZenohArgs {
    /// Bridge this host's domain over Zenoh, listening on ENDPOINT (e.g.
    /// `tcp/127.0.0.1:7447`; repeatable). One bridged node per host is enough.
    #[arg(long, value_name = "ENDPOINT")]
    zenoh_listen: Vec<String>,
    /// Bridge this host's domain over Zenoh, connecting to ENDPOINT (retried until it
    /// answers, and after a loss; repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    zenoh_connect: Vec<String>,
    /// Turn Zenoh's multicast scouting and gossip on (off by default: only the endpoints
    /// given are contacted).
    #[arg(long)]
    zenoh_discovery: bool,
    /// The first segment of every key this host's gateway uses: missions that share a Zenoh
    /// network (or a host's ports) keep apart by using different ones.
    #[arg(long, value_name = "NAME", default_value = "rauvi")]
    zenoh_namespace: String,
    /// The user this host presents on the link (with RAUVI_ZENOH_PASSWORD).
    #[arg(long, value_name = "USER", requires = "zenoh_users")]
    zenoh_user: Option<String>,
    /// The `user:password` lines accepted from peers.
    #[arg(long, value_name = "FILE", requires = "zenoh_user")]
    zenoh_users: Option<PathBuf>,
    /// A file holding the operator's access token (at least 16 characters): operators'
    /// commands from other hosts are taken only if they carry it, and this host's carry it.
    /// Without it, other hosts cannot command this one.
    #[arg(long, value_name = "FILE")]
    pub operator_token_file: Option<PathBuf>,
}

impl ZenohArgs {
    /// Whether a gateway is asked for.
    pub fn wanted(&self) -> bool {
        !self.zenoh_listen.is_empty() || !self.zenoh_connect.is_empty() || self.zenoh_discovery
    }

    /// The operator's access token, if a file was given.
    pub fn operator_token(&self) -> Result<Option<gateway::AccessToken>, Fail> {
        let Some(file) = &self.operator_token_file else {
            return Ok(None);
        };
        let text = std::fs::read_to_string(file).map_err(|e| {
            Fail(
                Exit::BadInput,
                format!("--operator-token-file {}: {e}", file.display()),
            )
        })?;
        gateway::AccessToken::new(&text).map(Some).map_err(|e| {
            Fail(
                Exit::BadInput,
                format!("--operator-token-file {}: {e}", file.display()),
            )
        })
    }

    /// The gateway's configuration.
    pub fn config(&self) -> Result<gateway::GatewayConfig, Fail> {
        let auth = match (&self.zenoh_user, &self.zenoh_users) {
            (Some(user), Some(file)) => {
                let password = std::env::var("RAUVI_ZENOH_PASSWORD").map_err(|_| {
                    Fail(
                        Exit::BadInput,
                        "--zenoh-user needs the password in RAUVI_ZENOH_PASSWORD".into(),
                    )
                })?;
                if !file.is_file() {
                    return Err(Fail(
                        Exit::BadInput,
                        format!("--zenoh-users {}: no such file", file.display()),
                    ));
                }
                Some(gateway::Auth {
                    user: user.clone(),
                    password,
                    dictionary: Some(file.clone()),
                })
            }
            _ => None,
        };
        let config = gateway::GatewayConfig {
            listen: self.zenoh_listen.clone(),
            connect: self.zenoh_connect.clone(),
            discovery: self.zenoh_discovery,
            auth,
            operator_token: self.operator_token()?,
            namespace: self.zenoh_namespace.clone(),
            ..gateway::GatewayConfig::default()
        };
        config
            .validate()
            .map_err(|e| Fail(Exit::BadInput, e.to_string()))?;
        Ok(config)
    }

    /// Starts the gateway on `domain` if one is asked for.
    pub fn start(&self, domain: &blackboard::Domain) -> Result<Option<gateway::Gateway>, Fail> {
        if !self.wanted() {
            return Ok(None);
        }
        let config = self.config()?;
        match gateway::Gateway::start(domain, &config) {
            Ok(g) => Ok(Some(g)),
            // Another node of this host bridges it already: this one uses that link.
            Err(e @ gateway::GatewayError::AlreadyBridged(_)) => {
                eprintln!("note: {e}; this node uses it");
                Ok(None)
            }
            Err(e) => Err(Fail(Exit::BadInput, e.to_string())),
        }
    }

    /// What the node's first line says of the link.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if !self.zenoh_listen.is_empty() {
            parts.push(format!("listening on {}", self.zenoh_listen.join(", ")));
        }
        if !self.zenoh_connect.is_empty() {
            parts.push(format!("connecting to {}", self.zenoh_connect.join(", ")));
        }
        if self.zenoh_discovery {
            parts.push("discovery on".into());
        }
        format!("bridged over Zenoh ({})", parts.join("; "))
    }
}

/// The lines a report gets from a gateway: the peers, their clocks, what crossed.
pub fn notes(stats: &gateway::GatewayStats) -> Vec<String> {
    let mut out = Vec::new();
    for c in &stats.clocks {
        out.push(format!(
            "host {}: clock offset {:+.3} ms (±{:.3} ms, half the round trip of the best of {} rounds)",
            c.peer,
            c.offset as f64 * 1e-6,
            c.rtt as f64 * 0.5e-6,
            c.rounds
        ));
    }
    out.push(format!(
        "zenoh gateway: {} messages ({:.1} kB) sent, {} ({:.1} kB) received, {} malformed, {} refused, {} stale records dropped",
        stats.sent,
        stats.bytes_sent as f64 * 1e-3,
        stats.received,
        stats.bytes_received as f64 * 1e-3,
        stats.malformed,
        stats.refused,
        stats.stale
    ));
    out.extend(stats.errors.iter().map(|e| format!("zenoh gateway: {e}")));
    out
}
