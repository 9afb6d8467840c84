//! Binding a mission's primitives to the architectures that execute them, before it starts.

use std::collections::BTreeMap;

use mcl::Catalog;
use mission::{Subsystem, TaskId};
use petri::Net;

use aal::Provider;

/// Who executes a task's actions.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Route {
    /// Architecture number `n` of the providers given to [`bind`].
    Architecture(usize),
    /// The executive itself: timers, constants, its own commands (`Logs`).
    Executive,
}

/// A primitive nobody provides.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Missing {
    /// The primitive.
    pub primitive: String,
    /// The subsystem the catalog says should run it.
    pub subsystem: String,
    /// How many task instances of the mission use it.
    pub uses: usize,
}

/// Why a mission cannot start on these architectures.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum BindError {
    /// Primitives no architecture provides.
    #[error("{}", missing_message(.missing, .providers))]
    Missing {
        /// Every missing primitive, sorted by name.
        missing: Vec<Missing>,
        /// What is connected: architecture and primitive count.
        providers: Vec<(String, usize)>,
    },
    /// Two architectures claim one primitive.
    #[error("primitive `{primitive}` is provided by both `{first}` and `{second}`")]
    Ambiguous {
        /// The primitive.
        primitive: String,
        /// One provider.
        first: String,
        /// The other.
        second: String,
    },
}

fn missing_message(missing: &[Missing], providers: &[(String, usize)]) -> String {
    let list: Vec<String> = missing
        .iter()
        .map(|m| format!("{} ({}, used {}×)", m.primitive, m.subsystem, m.uses))
        .collect();
    let connected = if providers.is_empty() {
        "no architecture is connected".to_owned()
    } else {
        let p: Vec<String> = providers
            .iter()
            .map(|(a, n)| format!("{a} ({n} primitives)"))
            .collect();
        format!("connected: {}", p.join(", "))
    };
    format!(
        "the mission uses {} primitive{} that no architecture provides: {}; {connected}",
        missing.len(),
        if missing.len() == 1 { "" } else { "s" },
        list.join(", ")
    )
}

/// Templates the executive runs itself.
fn executive_template(template: &str) -> bool {
    matches!(template, "timer" | "constant_ok" | "constant_fail")
}

/// The route of every task of a mission.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Bindings {
    routes: Vec<Route>,
    architectures: Vec<String>,
}

impl Bindings {
    /// Who runs `task`.
    pub fn route(&self, task: TaskId) -> Route {
        self.routes
            .get(task.index())
            .copied()
            .unwrap_or(Route::Executive)
    }

    /// The architectures, in the order given to [`bind`].
    pub fn architectures(&self) -> &[String] {
        &self.architectures
    }

    /// The tasks routed to architecture `n`.
    pub fn tasks_of(&self, n: usize) -> impl Iterator<Item = TaskId> + '_ {
        self.routes
            .iter()
            .enumerate()
            .filter(move |(_, r)| **r == Route::Architecture(n))
            .map(|(i, _)| TaskId(i as u32))
    }
}

/// Binds every task of `net` to the architecture that provides its primitive; refuses with
/// the complete list of what is missing.
pub fn bind(net: &Net, catalog: &Catalog, providers: &[Provider]) -> Result<Bindings, BindError> {
    let mut provider_of: BTreeMap<&str, usize> = BTreeMap::new();
    for (n, p) in providers.iter().enumerate() {
        for prim in &p.primitives {
            if let Some(&other) = provider_of.get(prim.as_str())
                && other != n
            {
                return Err(BindError::Ambiguous {
                    primitive: prim.clone(),
                    first: providers[other].architecture.clone(),
                    second: p.architecture.clone(),
                });
            }
            provider_of.insert(prim, n);
        }
    }
    let mut missing: BTreeMap<String, Missing> = BTreeMap::new();
    let mut routes = Vec::with_capacity(net.tasks().len());
    for task in net.tasks() {
        let subsystem = catalog.get(&task.primitive).map(|p| p.subsystem);
        let own_command = subsystem == Some(Subsystem::Executive) && &*task.template == "command";
        let route = if executive_template(&task.template) || own_command {
            Route::Executive
        } else if let Some(&n) = provider_of.get(&*task.primitive) {
            Route::Architecture(n)
        } else {
            let subsystem = match subsystem {
                Some(Subsystem::Vehicle) => "vehicle",
                Some(Subsystem::Arm) => "arm",
                Some(Subsystem::Executive) => "executive",
                None => "not in the catalog",
            };
            missing
                .entry(task.primitive.to_string())
                .or_insert_with(|| Missing {
                    primitive: task.primitive.to_string(),
                    subsystem: subsystem.to_owned(),
                    uses: 0,
                })
                .uses += 1;
            Route::Executive
        };
        routes.push(route);
    }
    if !missing.is_empty() {
        return Err(BindError::Missing {
            missing: missing.into_values().collect(),
            providers: providers
                .iter()
                .map(|p| (p.architecture.clone(), p.primitives.len()))
                .collect(),
        });
    }
    Ok(Bindings {
        routes,
        architectures: providers.iter().map(|p| p.architecture.clone()).collect(),
    })
}
