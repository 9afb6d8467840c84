//! The crate graph is the architecture (issue #20, item 1), checked on `cargo metadata`:
//! every workspace crate has a layer and depends (normally, for its tests, or to build) only
//! on crates of lower layers, so no dev-dependency makes a cycle; and the crates that run on
//! the robot link neither the MCL front end, the verifier nor the simulator, not even
//! through another crate. A crate added without a layer fails here until it is given one.

use std::collections::{BTreeMap, BTreeSet};

use serde_json::Value;

/// The layers, lowest first. A crate may depend on crates of strictly lower layers only.
const LAYERS: &[&[&str]] = &[
    // The shared mission types and the camera model: depend on nothing of rauvi.
    &["rauvi-mission", "rauvi-camera"],
    // Foundations: periodic tasks, the blackboard, the Petri-net core, the simulator.
    &[
        "rauvi-runtime",
        "rauvi-blackboard",
        "rauvi-petri",
        "rauvi-sim",
    ],
    // The AAL, image processing, the MCL compiler.
    &["rauvi-aal", "rauvi-vision", "rauvi-mcl"],
    // The architectures, the executive, the compile-time missions, the mosaic.
    &[
        "rauvi-vehicle",
        "rauvi-arm",
        "rauvi-mcs",
        "rauvi-mcl-macros",
        "rauvi-mosaic",
    ],
    // The simulated drivers: where architectures meet the simulator (closed-loop tests).
    &["rauvi-bridge"],
    // Joining it all: the runs, the hosts.
    &["rauvi-runner", "rauvi-gateway"],
    &["rauvi-hmi"],
    // What users call: the library facade and the command line.
    &["rauvi", "rauvi-cli"],
];

/// What runs on the robot: the AAL, the architectures and what they stand on.
const ONBOARD: &[&str] = &[
    "rauvi-aal",
    "rauvi-vehicle",
    "rauvi-arm",
    "rauvi-blackboard",
    "rauvi-runtime",
];

/// What the onboard set must never link.
const NOT_ONBOARD: &[&str] = &[
    "rauvi-mcl",
    "rauvi-mcl-macros",
    "rauvi-petri",
    "rauvi-sim",
    "rauvi-bridge",
];

/// The workspace's crates and their dependencies on other workspace crates: name →
/// [(dependency, kind)], kind `normal`, `dev` or `build`. A crate's dependency on itself (to
/// turn a feature on in its tests) is left out.
fn graph(metadata: &Value) -> BTreeMap<String, Vec<(String, String)>> {
    let packages = metadata["packages"].as_array().expect("packages");
    let ours: BTreeSet<&str> = packages.iter().filter_map(|p| p["name"].as_str()).collect();
    packages
        .iter()
        .map(|p| {
            let name = p["name"].as_str().expect("name");
            let deps = p["dependencies"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|d| {
                    let dep = d["name"].as_str()?;
                    (ours.contains(dep) && dep != name).then(|| {
                        let kind = d["kind"].as_str().unwrap_or("normal");
                        (dep.to_owned(), kind.to_owned())
                    })
                })
                .collect();
            (name.to_owned(), deps)
        })
        .collect()
}

fn layer_of(name: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&name))
}

/// Every breach of the layering in `graph`, said plainly.
fn breaches(graph: &BTreeMap<String, Vec<(String, String)>>) -> Vec<String> {
    let mut out = Vec::new();
    for (name, deps) in graph {
        let Some(here) = layer_of(name) else {
            out.push(format!("{name} has no layer in tests/layers.rs"));
            continue;
        };
        for (dep, kind) in deps {
            match layer_of(dep) {
                Some(there) if there < here => {}
                Some(there) => out.push(format!(
                    "{name} (layer {here}) has a {kind} dependency on {dep} (layer {there}): \
                     a crate depends only on lower layers"
                )),
                None => {} // said once, as its own crate
            }
        }
    }
    for &onboard in ONBOARD {
        let mut seen = BTreeSet::new();
        let mut path: BTreeMap<String, String> = BTreeMap::new();
        let mut todo = vec![onboard.to_owned()];
        while let Some(c) = todo.pop() {
            for (dep, kind) in graph.get(&c).into_iter().flatten() {
                if kind == "normal" && seen.insert(dep.clone()) {
                    path.insert(dep.clone(), c.clone());
                    todo.push(dep.clone());
                }
            }
        }
        for bad in NOT_ONBOARD.iter().filter(|b| seen.contains(**b)) {
            let mut chain = vec![bad.to_string()];
            while let Some(up) = path.get(chain.last().expect("non-empty")) {
                chain.push(up.clone());
                if up == onboard {
                    break;
                }
            }
            chain.reverse();
            out.push(format!(
                "{onboard} runs on the robot and links {bad}: {}",
                chain.join(" → ")
            ));
        }
    }
    out
}

fn metadata() -> Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let out = std::process::Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata's JSON")
}

#[test]
fn every_crate_depends_only_on_lower_layers_and_the_robot_links_no_compiler() {
    let g = graph(&metadata());
    assert!(g.len() >= 20, "the workspace's crates: {:?}", g.keys());
    for c in ONBOARD.iter().chain(NOT_ONBOARD) {
        assert!(g.contains_key(*c), "{c} is a workspace crate");
    }
    let found = breaches(&g);
    assert!(found.is_empty(), "{found:#?}");
}

/// A graph from `(crate, [(dependency, kind)])` rows, for the checker's own tests.
fn fake(rows: &[(&str, &[(&str, &str)])]) -> BTreeMap<String, Vec<(String, String)>> {
    rows.iter()
        .map(|(n, deps)| {
            let deps = deps
                .iter()
                .map(|(d, k)| (d.to_string(), k.to_string()))
                .collect();
            (n.to_string(), deps)
        })
        .collect()
}

#[test]
fn the_checker_catches_an_upward_dependency_a_dev_cycle_a_compiler_on_board_and_a_new_crate() {
    let clean = fake(&[
        ("rauvi-mission", &[]),
        ("rauvi-petri", &[("rauvi-mission", "normal")]),
        ("rauvi-aal", &[("rauvi-mission", "normal")]),
        ("rauvi-vehicle", &[("rauvi-aal", "normal")]),
        ("rauvi-bridge", &[("rauvi-vehicle", "normal")]),
    ]);
    assert!(breaches(&clean).is_empty(), "{:?}", breaches(&clean));

    // The architecture's tests on the simulated drivers: a cycle through dev-dependencies.
    let mut cycle = clean.clone();
    cycle
        .get_mut("rauvi-vehicle")
        .expect("vehicle")
        .push(("rauvi-bridge".into(), "dev".into()));
    let b = breaches(&cycle);
    assert_eq!(b.len(), 1, "{b:?}");
    assert!(b[0].contains("rauvi-vehicle (layer 3) has a dev dependency on rauvi-bridge"));

    // The AAL linking the compiler for its catalog: upward, and on board through the vehicle.
    let mut compiler = clean.clone();
    compiler.insert(
        "rauvi-mcl".into(),
        vec![("rauvi-petri".into(), "normal".into())],
    );
    compiler
        .get_mut("rauvi-aal")
        .expect("aal")
        .push(("rauvi-mcl".into(), "normal".into()));
    let b = breaches(&compiler);
    assert!(
        b.iter()
            .any(|m| m.contains("rauvi-aal (layer 2) has a normal dependency on rauvi-mcl")),
        "{b:?}"
    );
    assert!(
        b.iter().any(|m| m.contains(
            "rauvi-vehicle runs on the robot and links rauvi-mcl: rauvi-vehicle → rauvi-aal → rauvi-mcl"
        )),
        "{b:?}"
    );
    // The verifier reached downward (a legal layer) still may not be on board.
    let mut petri = clean.clone();
    petri
        .get_mut("rauvi-vehicle")
        .expect("vehicle")
        .push(("rauvi-petri".into(), "normal".into()));
    let b = breaches(&petri);
    assert_eq!(
        b,
        ["rauvi-vehicle runs on the robot and links rauvi-petri: rauvi-vehicle → rauvi-petri"]
    );

    let mut new = clean;
    new.insert("rauvi-new".into(), vec![]);
    assert_eq!(
        breaches(&new),
        ["rauvi-new has no layer in tests/layers.rs"]
    );
}
