//! What a gateway is told: where it listens and connects, which architectures it carries,
//! how peers authenticate, and the Zenoh configuration made from it (multicast scouting and
//! gossip off, no listener but the ones given).

use std::time::Duration;

use crate::GatewayError;

/// User and password authentication of the Zenoh link (Zenoh's `usrpwd`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Auth {
    /// The user this gateway presents.
    pub user: String,
    /// Its password.
    pub password: String,
    /// A file of `user:password` lines this gateway accepts from peers (`None`: it accepts
    /// only peers presenting its own user and password).
    pub dictionary: Option<std::path::PathBuf>,
}

/// A gateway's configuration.
#[derive(Clone, Debug)]
pub struct GatewayConfig {
    /// Zenoh endpoints to listen on (`tcp/127.0.0.1:7447`).
    pub listen: Vec<String>,
    /// Zenoh endpoints to connect to (retried until they answer, and after a loss).
    pub connect: Vec<String>,
    /// The architectures whose AAL services are carried (`vehicle`, `arm`).
    pub architectures: Vec<String>,
    /// The first segment of every key expression (several missions on one Zenoh network
    /// use several).
    pub namespace: String,
    /// Multicast scouting and gossip (off: only the endpoints given are ever contacted).
    pub discovery: bool,
    /// Authentication of the link.
    pub auth: Option<Auth>,
    /// The operator's access token. Operators' commands from other hosts are published here
    /// only if they carry it; the commands this host's operators send carry it. Without
    /// one, this host takes no command from elsewhere (read-only from the other hosts) and
    /// its own operators' commands are refused there. It travels with each command: use TLS
    /// on a link others can read.
    pub operator_token: Option<aal::AccessToken>,
    /// How often the services without a wake-up of their own (sensor readings, commands,
    /// blackboard records) are read; AAL events and actions are carried when they arrive.
    pub poll: Duration,
    /// Zenoh's link lease: a peer silent for this long is dropped and reconnected.
    pub lease: Duration,
}

impl Default for GatewayConfig {
    fn default() -> Self {
        Self {
            listen: Vec::new(),
            connect: Vec::new(),
            architectures: vec!["vehicle".into(), "arm".into()],
            namespace: "rauvi".into(),
            discovery: false,
            auth: None,
            operator_token: None,
            poll: Duration::from_millis(2),
            lease: Duration::from_secs(2),
        }
    }
}

fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items
        .iter()
        .map(|e| format!("\"{}\"", e.replace('\\', "\\\\").replace('"', "\\\"")))
        .collect();
    format!("[{}]", quoted.join(","))
}

fn json_str(s: &str) -> String {
    json_list(&[s.to_owned()])
        .trim_start_matches('[')
        .trim_end_matches(']')
        .to_owned()
}

impl GatewayConfig {
    /// Checks what Zenoh would only refuse later, naming the bad field.
    pub fn validate(&self) -> Result<(), GatewayError> {
        if self.listen.is_empty() && self.connect.is_empty() && !self.discovery {
            return Err(GatewayError::Config(
                "a gateway needs an endpoint to listen on or to connect to (or discovery on)"
                    .into(),
            ));
        }
        for e in self.listen.iter().chain(&self.connect) {
            let ok = e
                .split_once('/')
                .is_some_and(|(proto, addr)| !proto.is_empty() && addr.contains(':'));
            if !ok {
                return Err(GatewayError::Config(format!(
                    "`{e}` is not a Zenoh endpoint: write PROTOCOL/ADDRESS:PORT, e.g. tcp/127.0.0.1:7447"
                )));
            }
        }
        let segment_ok = |s: &str| {
            !s.is_empty()
                && s.bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
        };
        if !segment_ok(&self.namespace) {
            return Err(GatewayError::Config(format!(
                "namespace `{}`: use letters, digits, `_` or `-`",
                self.namespace
            )));
        }
        if let Some(a) = self.architectures.iter().find(|a| !segment_ok(a)) {
            return Err(GatewayError::Config(format!(
                "architecture `{a}`: use letters, digits, `_` or `-`"
            )));
        }
        if self.poll.is_zero() || self.poll > Duration::from_millis(100) {
            return Err(GatewayError::Config(format!(
                "poll period {:?}: give 1 µs to 100 ms",
                self.poll
            )));
        }
        if self.lease < Duration::from_millis(100) {
            return Err(GatewayError::Config(format!(
                "lease {:?}: give at least 100 ms",
                self.lease
            )));
        }
        Ok(())
    }

    /// The Zenoh configuration: peer mode, the endpoints given and no others, multicast
    /// scouting and gossip off unless `discovery`, reconnection within a second.
    pub fn zenoh(&self) -> Result<zenoh::Config, GatewayError> {
        self.validate()?;
        let mut c = zenoh::Config::default();
        let mut set = |key: &str, value: String| {
            c.insert_json5(key, &value)
                .map_err(|e| GatewayError::Config(format!("zenoh {key} = {value}: {e}")))
        };
        set("mode", json_str("peer"))?;
        set("listen/endpoints", json_list(&self.listen))?;
        set("connect/endpoints", json_list(&self.connect))?;
        set("scouting/multicast/enabled", self.discovery.to_string())?;
        set("scouting/gossip/enabled", self.discovery.to_string())?;
        set(
            "connect/retry",
            "{period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2}".into(),
        )?;
        set(
            "transport/link/tx/lease",
            (self.lease.as_millis() as u64).to_string(),
        )?;
        set("transport/link/tx/keep_alive", "4".into())?;
        // Nothing of the admin space or a timestamp is needed.
        set("timestamping/enabled", "false".into())?;
        if let Some(a) = &self.auth {
            set("transport/auth/usrpwd/user", json_str(&a.user))?;
            set("transport/auth/usrpwd/password", json_str(&a.password))?;
            if let Some(d) = &a.dictionary {
                set(
                    "transport/auth/usrpwd/dictionary_file",
                    json_str(&d.to_string_lossy()),
                )?;
            }
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_fields_are_named() {
        let c = GatewayConfig::default();
        assert!(c.validate().is_err(), "no endpoint at all");
        let c = GatewayConfig {
            listen: vec!["127.0.0.1:7447".into()],
            ..GatewayConfig::default()
        };
        let e = c
            .validate()
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains("127.0.0.1:7447") && e.contains("PROTOCOL"),
            "{e}"
        );
        let c = GatewayConfig {
            connect: vec!["tcp/127.0.0.1:7447".into()],
            architectures: vec!["ve hicle".into()],
            ..GatewayConfig::default()
        };
        assert!(c.validate().is_err());
    }

    #[test]
    fn the_zenoh_configuration_scouts_nothing_and_listens_only_where_told() {
        let c = GatewayConfig {
            connect: vec!["tcp/127.0.0.1:7447".into()],
            ..GatewayConfig::default()
        };
        let z = c.zenoh().map_err(|e| e.to_string());
        let z = match z {
            Ok(z) => z,
            Err(e) => panic!("{e}"),
        };
        let text = format!("{z}");
        assert!(text.contains("tcp/127.0.0.1:7447"), "{text}");
        let get = |key: &str| z.get_json(key).unwrap_or_default();
        assert_eq!(get("scouting/multicast/enabled"), "false");
        assert_eq!(get("scouting/gossip/enabled"), "false");
        assert_eq!(get("listen/endpoints"), "[]");
    }
}
