//! The CLI end to end: exit codes (0 proved, 1 a property fails, 2 bad input or usage),
//! outputs of every format, diagnostics on standard error.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rauvi-cli"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn verify_the_corrected_mission_proves_it() {
    let o = cli(&[
        "verify",
        "missions/object_recovery.mcl",
        "--params",
        "missions/object_recovery.params.toml",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    assert!(out.contains("PROVED"));
    assert!(
        out.contains("runs its body when: StationKeeping() fails; ReshapeHand(HAND_CHARACTERISTICS) fails; ReachTarget(OBJECT_X, OBJECT_Y) fails; Grasp() fails; TakeObject() fails"),
        "{out}"
    );
    assert!(out.contains("ends ok when: TakeObject() ends ok"), "{out}");
    assert!(!out.contains("unbound"), "all parameters bound: {out}");
}

#[test]
fn verify_and_compile_take_the_parameters_next_to_the_mission() {
    let o = cli(&["verify", "missions/object_recovery.mcl"]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(out.contains("parameters bound: GRASP_TIME=600"), "{out}");
    assert!(!out.contains("unbound"), "{out}");
    let o = cli(&["compile", "missions/object_recovery.mcl"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(!text(&o.stderr).contains("unbound"), "{}", text(&o.stderr));
}

#[test]
fn unbound_parameters_verify_and_are_listed() {
    // A copy without its parameters file.
    let dir = std::env::temp_dir().join(format!("rauvi_unbound_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mission = dir.join("m.mcl");
    std::fs::copy(root().join("missions/object_recovery.mcl"), &mission).expect("copy");
    let o = cli(&["verify", &mission.display().to_string()]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(o.status.code(), Some(0));
    assert!(
        text(&o.stdout).contains("parameters unbound (verifies, cannot run): GRASP_TIME"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn require_final_proves_the_shipped_mission_ends_surfaced_and_refutes_fig5() {
    let o = cli(&[
        "verify",
        "missions/object_recovery.mcl",
        "--require-final",
        "Surface,AbortMission",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    assert!(
        out.contains("every path from rest + Begin ends with Surface or AbortMission"),
        "{out}"
    );
    // The corrected Fig. 5 as it shipped before: a failure outside the catch block stays
    // submerged.
    let o = cli(&[
        "verify",
        "missions/paper/fig5_brace_fixed.mcl",
        "--require-final",
        "Surface,AbortMission",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}{}", text(&o.stderr));
    assert!(
        out.contains("require-final fails: a path ends with"),
        "{out}"
    );
    assert!(out.contains("counterexample"), "{out}");
    assert!(out.contains("FAILED"), "{out}");
    // Only Surface allowed: the catch block's AbortMission is a violation too.
    let o = cli(&[
        "verify",
        "missions/object_recovery.mcl",
        "--require-final",
        "Surface",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("a path ends with AbortMission() as the last vehicle action started"),
        "{out}"
    );
    // Not a vehicle action: bad input.
    let o = cli(&[
        "verify",
        "missions/object_recovery.mcl",
        "--require-final",
        "Grasp",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("not a vehicle action or behaviour"));
}

#[test]
fn the_figure_as_printed_is_bad_input_with_the_brace_hint() {
    let o = cli(&["verify", "missions/paper/fig5_as_printed.mcl"]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("E0107") && err.contains("move the `}` from line 15"),
        "{err}"
    );
}

#[test]
fn the_paper_loop_is_shown_by_verify() {
    let o = cli(&["verify", "missions/paper/fig5_brace_fixed.mcl"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(
        text(&o.stderr).contains("when `TakeObject()` succeeds, this loop runs its body again")
    );
    assert!(
        text(&o.stdout)
            .contains("runs its body when: LostTargetContact() ends ok; TakeObject() ends ok")
    );
}

#[test]
fn exhaustive_verify_reports_states_and_the_bound() {
    let dir = std::env::temp_dir().join(format!("rauvi-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let m = dir.join("small.mcl");
    std::fs::write(&m, "mission {\n  try { Goto(1, 2); Surface() } catch { WaterLeakage() } do { AbortMission() }\n}\n").expect("write");
    let o = cli(&["verify", m.to_str().expect("utf8"), "--exhaustive"]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("exhaustive from rest + Begin (partial-order reduced):")
            && out.contains("every property holds"),
        "{out}"
    );
    let o = cli(&[
        "verify",
        m.to_str().expect("utf8"),
        "--exhaustive",
        "--max-states",
        "5",
    ]);
    assert_eq!(o.status.code(), Some(0), "the certificate still proves it");
    assert!(text(&o.stdout).contains("inconclusive"));
    let o = cli(&[
        "verify",
        m.to_str().expect("utf8"),
        "--exhaustive",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["proved"], true);
    let states = |v: &serde_json::Value| v["exhaustive"]["runs"][1]["states"].as_u64();
    let reduced = states(&v).expect("states");
    assert!(reduced > 5);
    assert_eq!(v["exhaustive"]["runs"][1]["reduced"], true);
    // The full search, the second opinion: the same verdict over more markings.
    let o = cli(&[
        "verify",
        m.to_str().expect("utf8"),
        "--exhaustive",
        "--no-reduction",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["proved"], true);
    assert_eq!(v["exhaustive"]["runs"][1]["reduced"], false);
    assert!(states(&v).expect("states") > reduced, "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compile_writes_every_format() {
    let dir = std::env::temp_dir().join(format!("rauvi-cli-fmt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    for (fmt, needle) in [
        ("json", "\"format\": \"rauvi-petri-net\""),
        ("pnml", "<pnml"),
        ("dot", "digraph net"),
        ("promela", "active proctype net"),
    ] {
        let out = dir.join(format!("m.{fmt}"));
        let o = cli(&[
            "compile",
            "missions/object_recovery.mcl",
            "--format",
            fmt,
            "-o",
            out.to_str().expect("utf8"),
        ]);
        assert_eq!(o.status.code(), Some(0), "{fmt}: {}", text(&o.stderr));
        let body = std::fs::read_to_string(&out).expect("written");
        assert!(body.contains(needle), "{fmt}");
    }
    let json = std::fs::read_to_string(dir.join("m.json")).expect("json");
    let (net, root) = petri::export::from_json(&json).expect("reads back");
    assert!(
        !petri::instant_facts(&net, &root).instant_ok,
        "the mission waits for events"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_and_usage_exit_2() {
    assert_eq!(cli(&["verify", "missions/none.mcl"]).status.code(), Some(2));
    assert_eq!(cli(&["frobnicate"]).status.code(), Some(2));
    let o = cli(&[
        "verify",
        "missions/object_recovery.mcl",
        "--param",
        "OBJECT_X=north",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("`OBJECT_X` = `north` is not a number"));
    let o = cli(&[
        "verify",
        "missions/object_recovery.mcl",
        "--param",
        "lower=1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("not a parameter name"));
}

#[test]
fn version_and_help_have_examples() {
    let o = cli(&["--version"]);
    assert!(text(&o.stdout).starts_with("rauvi-cli "));
    for sub in ["compile", "verify", "instantiate", "catalog"] {
        let o = cli(&[sub, "--help"]);
        assert!(text(&o.stdout).contains("Example"), "{sub}");
    }
    // Every command's help lists its exit codes, from the one exit-code type.
    let subs: &[&[&str]] = &[
        &[],
        &["compile"],
        &["verify"],
        &["instantiate"],
        &["run"],
        &["campaign"],
        &["inspect"],
        &["catalog"],
        &["node"],
        &["node", "architectures"],
        &["node", "sim"],
        &["node", "vehicle"],
        &["node", "arm"],
        &["node", "mcs"],
    ];
    for sub in subs {
        let args: Vec<&str> = sub.iter().copied().chain(["--help"]).collect();
        let help = text(&cli(&args).stdout);
        let codes = help
            .split("Exit codes:")
            .nth(1)
            .unwrap_or_else(|| panic!("{sub:?}: {help}"));
        assert!(
            codes.contains("  2  bad input or usage"),
            "{sub:?}: {codes}"
        );
    }
    let run = text(&cli(&["run", "--help"]).stdout);
    for code in [
        "0  done",
        "1  a property fails",
        "3  the operator",
        "4  still running",
        "5  the mission ended ok through",
        "130  interrupted",
    ] {
        assert!(run.contains(code), "run --help lacks {code}: {run}");
    }
}

#[test]
fn catalog_lists_every_fig5_primitive() {
    let o = cli(&["catalog"]);
    let out = text(&o.stdout);
    for p in [
        "Vehicle",
        "Manipulator",
        "Mode",
        "Logs",
        "True",
        "HeartBeat",
        "AchieveAltitude",
        "KeepAltitude",
        "Goto",
        "Lights",
        "SearchObject",
        "StationKeeping",
        "ReshapeHand",
        "ReachTarget",
        "LostTargetContact",
        "Grasp",
        "TakeObject",
        "Surface",
        "Timeout",
        "LowBattery",
        "WaterLeakage",
        "AbortMission",
    ] {
        assert!(
            out.lines().any(|l| l.starts_with(&format!("{p}("))),
            "{p} missing"
        );
    }
}

#[test]
fn instantiate_binds_the_hmi_parameters_and_the_result_runs_through_verify() {
    let dir = std::env::temp_dir().join(format!("rauvi-cli-inst-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let out = dir.join("mission.mcl");
    let o = cli(&[
        "instantiate",
        "--hmi",
        "missions/paper/fig4_object_recovery.xml",
        "--template",
        "missions/object_recovery.mcl",
        "--origin",
        "20,-30",
        "--metres-per-pixel",
        "0.02",
        "--params",
        "missions/object_recovery.params.toml",
        "-o",
        out.to_str().expect("utf8"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let m = std::fs::read_to_string(&out).expect("written");
    assert!(m.contains("Goto(12.56, -15.12)"), "{m}");
    let v = cli(&["verify", out.to_str().expect("utf8")]);
    assert_eq!(v.status.code(), Some(0));
    assert!(
        !text(&v.stdout).contains("unbound"),
        "every parameter is bound"
    );
    // A broken HMI file is bad input naming the field.
    let bad = dir.join("bad.xml");
    std::fs::write(
        &bad,
        "<Root><Target><TargetWidth>wide</TargetWidth></Target></Root>",
    )
    .expect("write");
    let o = cli(&[
        "instantiate",
        "--hmi",
        bad.to_str().expect("utf8"),
        "--template",
        "missions/object_recovery.mcl",
        "--georef",
        "missions/hmi/mosaic_georef.toml",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("Intervention/Type") || text(&o.stderr).contains("TargetWidth"),
        "{}",
        text(&o.stderr)
    );
    let o = cli(&[
        "instantiate",
        "--hmi",
        "missions/paper/fig4_object_recovery.xml",
        "--template",
        "missions/object_recovery.mcl",
    ]);
    assert_eq!(o.status.code(), Some(2), "a georeference is required");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn campaign_refuses_bad_ranges_and_runs_a_world() {
    for (args, says) in [
        (
            &["--vary", "gravity=2"][..],
            "not something a campaign varies",
        ),
        (
            &["--vary", "current=0.5:0.1"][..],
            "low end is above the high end",
        ),
        (&["--vary", "offset=nan"][..], "not a finite number"),
        (&["--worlds", "0"][..], "at least one world"),
        (&["--min-success", "2"][..], "a rate in [0, 1]"),
    ] {
        let mut all = vec!["campaign", "missions/object_recovery.mcl"];
        all.extend_from_slice(args);
        let o = cli(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            text(&o.stderr).contains(says),
            "{args:?}: {}",
            text(&o.stderr)
        );
    }
    let dir = std::env::temp_dir().join(format!("rauvi_cli_campaign_{}", std::process::id()));
    let out = dir.display().to_string();
    let o = cli(&[
        "campaign",
        "missions/object_recovery.mcl",
        "--worlds",
        "1",
        "--vary",
        "current=off",
        "--vary",
        "offset=off",
        "--out",
        &out,
        "--min-success",
        "1",
    ]);
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}{}", text(&o.stderr));
    assert!(stdout.contains("success 1/1 (100.0 %)"), "{stdout}");
    // The slowest success is listed with the command that runs it again.
    assert!(stdout.contains("--scenario"), "{stdout}");
    let json = std::fs::read_to_string(dir.join("campaign.json")).expect("campaign.json");
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    assert_eq!(v["summary"]["successes"], 1);
    assert!(dir.join("world-0000.toml").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_closed_standard_output_is_no_panic() {
    // `rauvi-cli compile ... | head -c 10`: the net's JSON (about 100 kB, more than a pipe
    // holds) is still being written when the reader goes away.
    use std::io::Read;
    let mut child = Command::new(env!("CARGO_BIN_EXE_rauvi-cli"))
        .args(["compile", "missions/object_recovery.mcl"])
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("runs");
    let mut stdout = child.stdout.take().expect("stdout");
    let mut first = [0u8; 10];
    stdout.read_exact(&mut first).expect("ten bytes");
    drop(stdout);
    let out = child.wait_with_output().expect("ends");
    assert!(first.starts_with(b"{"), "{first:?}");
    assert_ne!(out.status.code(), Some(101), "{}", text(&out.stderr));
    assert!(
        !text(&out.stderr).contains("panicked"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn hmi_refuses_to_serve_the_network_without_a_token() {
    let o = cli(&["hmi", "--listen", "0.0.0.0:18090"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--token"), "{}", text(&o.stderr));
    let o = cli(&["hmi", "--listen", "0.0.0.0:18090", "--token", "short"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("at least 16"),
        "{}",
        text(&o.stderr)
    );
    let o = cli(&["hmi", "--mosaic", "missions"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("no mosaic.png"),
        "{}",
        text(&o.stderr)
    );
}
