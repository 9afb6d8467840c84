//! Which iceoryx2 resources a process uses: the config (its file-name prefix keeps one
//! rauvi system, or one test, apart from every other on the machine) and the node.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use iceoryx2::prelude::*;

use crate::{Error, Ipc};

/// The environment variable that carries a domain's prefix to a child process.
pub const PREFIX_ENV: &str = "RAUVI_IOX2_PREFIX";

/// The environment variable that tells a test binary re-run by [`Domain::child`] which
/// role to play.
pub const ROLE_ENV: &str = "RAUVI_TEST_ROLE";

/// The prefix of the default domain (`rauvi-cli run` and the nodes it starts).
pub const DEFAULT_PREFIX: &str = "rauvi_";

/// A set of iceoryx2 services that see each other: every file they create in `/dev/shm` and
/// in the iceoryx2 root directory starts with the domain's prefix.
#[derive(Clone, Debug)]
pub struct Domain {
    config: Config,
    prefix: String,
}

static ISOLATED: AtomicU64 = AtomicU64::new(0);

impl Domain {
    /// The domain with this prefix (letters, digits and `_`, at most 32 characters).
    pub fn with_prefix(prefix: &str) -> Result<Self, Error> {
        let valid = !prefix.is_empty()
            && prefix.len() <= 32
            && prefix
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_');
        let bad = || Error::Prefix(prefix.to_owned());
        if !valid {
            return Err(bad());
        }
        let mut config = Config::default();
        config.global.prefix = FileName::new(prefix.as_bytes()).map_err(|_| bad())?;
        Ok(Self {
            config,
            prefix: prefix.to_owned(),
        })
    }

    /// The default domain, or the one named by [`PREFIX_ENV`] if it is set.
    pub fn from_env() -> Result<Self, Error> {
        match std::env::var(PREFIX_ENV) {
            Ok(prefix) => Self::with_prefix(&prefix),
            Err(_) => Self::with_prefix(DEFAULT_PREFIX),
        }
    }

    /// A domain no other process uses (tests: parallel `cargo test` processes share
    /// `/dev/shm`). `tag` makes leftovers recognisable; the guard removes them on drop.
    pub fn isolated(tag: &str) -> Isolated {
        let n = ISOLATED.fetch_add(1, Ordering::Relaxed);
        let prefix = Self::isolated_prefix(tag, std::process::id(), n);
        let domain = Self::with_prefix(&prefix)
            .unwrap_or_else(|_| Self::with_prefix(DEFAULT_PREFIX).expect("the default is valid"));
        Isolated { domain }
    }

    /// The prefix [`Domain::isolated`] gives the `n`th domain tagged `tag` of process `pid`
    /// (to remove the files of a process that was killed).
    pub fn isolated_prefix(tag: &str, pid: u32, n: u64) -> String {
        let tag: String = tag
            .chars()
            .filter(char::is_ascii_alphanumeric)
            .take(8)
            .collect();
        format!("rv{tag}_{pid}_{n}_")
    }

    /// A command that runs the current executable again as a child process in this domain,
    /// playing `role` (see [`Domain::child_role`]): how the cross-process tests start writers
    /// and architectures that they can then kill. Those test binaries are `harness = false`:
    /// their `main` plays the role when one is given, and runs the tests otherwise, so a
    /// child is never counted as a test. Its standard output is discarded.
    pub fn child(&self, role: &str) -> std::io::Result<std::process::Command> {
        let mut cmd = std::process::Command::new(std::env::current_exe()?);
        cmd.env(ROLE_ENV, role)
            .env(PREFIX_ENV, &self.prefix)
            .stdout(std::process::Stdio::null());
        Ok(cmd)
    }

    /// The role this process was given by [`Domain::child`], if it is such a child.
    pub fn child_role() -> Option<String> {
        std::env::var(ROLE_ENV).ok()
    }

    /// The prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The iceoryx2 config.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// A node of this domain. `name` shows in iceoryx2's node list.
    pub fn node(&self, name: &str) -> Result<Arc<Node<Ipc>>, Error> {
        let node_name = NodeName::new(name).map_err(|e| Error::iox("node name", e))?;
        NodeBuilder::new()
            .config(&self.config)
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Ipc>()
            .map(Arc::new)
            .map_err(|e| Error::iox("creating a node", e))
    }

    /// Removes every file of this domain (services, nodes, shared memory). Only for a domain
    /// whose processes have all ended.
    pub fn remove_files(&self) {
        let root = PathBuf::from(self.config.global.root_path().to_string());
        for dir in [Path::new("/dev/shm"), root.as_path()] {
            remove_prefixed(dir, &self.prefix, 0);
        }
    }
}

fn remove_prefixed(dir: &Path, prefix: &str, depth: u32) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let ours = entry.file_name().to_string_lossy().starts_with(prefix);
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        if ours {
            let _ = if is_dir {
                std::fs::remove_dir_all(&path)
            } else {
                std::fs::remove_file(&path)
            };
        } else if is_dir && depth < 4 {
            remove_prefixed(&path, prefix, depth + 1);
        }
    }
}

/// A domain for one test; its files are removed when the guard drops.
#[derive(Debug)]
pub struct Isolated {
    domain: Domain,
}

impl std::ops::Deref for Isolated {
    type Target = Domain;
    fn deref(&self) -> &Domain {
        &self.domain
    }
}

impl Drop for Isolated {
    fn drop(&mut self) {
        self.domain.remove_files();
    }
}
