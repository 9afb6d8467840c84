//! Every example runs to its end and says what it did (cargo builds the examples for
//! `cargo test`; each is run here as the program a user would run).

use std::path::PathBuf;
use std::process::Command;

fn example(name: &str) -> PathBuf {
    // target/<profile>/deps/examples-<hash> → target/<profile>/examples/<name>
    let exe = std::env::current_exe().expect("the test binary");
    let dir = exe
        .parent()
        .and_then(|deps| deps.parent())
        .expect("target/<profile>")
        .join("examples");
    let path = dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(
        path.exists(),
        "{} is not built (cargo test builds the examples)",
        path.display()
    );
    path
}

/// Runs example `name` with `args`; its standard output.
fn run(name: &str, args: &[&str]) -> String {
    let out = Command::new(example(name))
        .args(args)
        .output()
        .expect("the example starts");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{name} failed ({}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn verify_and_export_proves_the_mission_twice_and_writes_the_net() {
    let dir = std::env::temp_dir().join(format!("rauvi-example-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let out = run("verify_and_export", &[dir.to_str().expect("utf-8")]);
    assert!(out.contains("proved by construction: true"), "{out}");
    assert!(out.contains("proved by exploration: true"), "{out}");
    let dot = std::fs::read_to_string(dir.join("mission.dot")).expect("the DOT file");
    let pnml = std::fs::read_to_string(dir.join("mission.pnml")).expect("the PNML file");
    assert!(dot.starts_with("digraph") && dot.contains("Goto"), "{dot}");
    assert!(
        pnml.contains("<pnml") && pnml.contains("<transition"),
        "{pnml}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn observe_a_run_flies_the_mission_in_the_simulator() {
    let out = run("observe_a_run", &[]);
    assert!(out.contains("actions dispatched"), "{out}");
}

#[test]
fn own_vehicle_runs_the_mission_in_one_process() {
    let out = run("own_vehicle", &[]);
    assert!(out.contains("mission: Ok"), "{out}");
    // The report's timeline: Goto and Surface, each the fake's 0.2 s.
    assert!(
        out.contains("Goto(2, 1)") && out.contains("Surface()"),
        "{out}"
    );
}

#[test]
fn own_vehicle_process_runs_the_mission_against_another_process() {
    let out = run("own_vehicle_process", &[]);
    assert!(out.contains("mission: Some(Ok)"), "{out}");
}

#[test]
fn mission_macro_plays_a_mission_proved_at_build_time_with_an_own_catalog() {
    let out = run("mission_macro", &[]);
    assert!(out.contains("proved again at start: Exhaustive"), "{out}");
    assert!(out.contains("mission: Some(Ok)"), "{out}");
}
