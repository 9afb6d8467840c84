//! `rauvi-cli run` and `inspect` end to end: the nominal mission, its MCAP log read back by
//! independent readers (the `mcap` crate's, and the official Python package when installed),
//! Ctrl-C and a killed run, bad input.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn cli() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rauvi-cli"));
    c.current_dir(root());
    c
}

fn out(args: &[&str]) -> Output {
    cli().args(args).output().expect("runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rauvi-cli-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// The nominal intervention's channels: its visual search's camera frames too.
const TOPICS: [(&str, &str); 26] = [
    ("/camera/image", "foxglove.CompressedImage"),
    ("/camera/calibration", "foxglove.CameraCalibration"),
    ("/camera/navigation", "rauvi.ImageNavigation"),
    ("/camera/truth", "rauvi.ImageTruth"),
    ("/tf", "foxglove.FrameTransform"),
    ("/vehicle/path", "foxglove.PosesInFrame"),
    ("/vehicle/estimate_path", "foxglove.PosesInFrame"),
    ("/scene", "foxglove.SceneUpdate"),
    ("/mission/log", "foxglove.Log"),
    ("/mission/records", "rauvi.Record"),
    ("/mission/marking", "rauvi.Marking"),
    ("/mission/net", "rauvi.Net"),
    ("/mission/primitives", "rauvi.Primitives"),
    ("/vehicle/state", "rauvi.VehicleState"),
    ("/vehicle/navigation", "rauvi.Navigation"),
    ("/arm/state", "rauvi.ArmState"),
    ("/object/state", "rauvi.ObjectState"),
    ("/runtime/tasks", "rauvi.TaskStats"),
    ("/mission/report", "rauvi.Report"),
    ("/sensors/dvl", "rauvi.Dvl"),
    ("/sensors/depth", "rauvi.Depth"),
    ("/sensors/ahrs", "rauvi.Ahrs"),
    ("/sensors/usbl", "rauvi.Usbl"),
    ("/sensors/altimeter", "rauvi.Altimeter"),
    ("/sensors/arm", "rauvi.ArmSensors"),
    ("/sensors/safety", "rauvi.Safety"),
];

#[test]
fn the_nominal_mission_runs_ok_and_its_log_reads_back() {
    let log = tmp("nominal.mcap");
    let o = out(&[
        "run",
        "missions/object_recovery.mcl",
        "--json",
        "--log",
        log.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON report");
    assert_eq!(report["outcome"], "ok");
    assert_eq!(report["final_state"]["object_held"], true);
    let duration = report["duration"].as_f64().expect("duration");

    // The mcap crate's reader: summary, channels, schemas, every message JSON.
    let bytes = std::fs::read(&log).expect("log");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary readable")
        .expect("a summary");
    let stats = summary.stats.as_ref().expect("statistics");
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut schemas: BTreeMap<String, String> = BTreeMap::new();
    let mut lines = Vec::new();
    for m in mcap::MessageStream::new(&bytes).expect("stream") {
        let m = m.expect("message");
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(m.channel.message_encoding, "json");
        let _: serde_json::Value = serde_json::from_slice(&schema.data).expect("schema JSON");
        schemas.insert(m.channel.topic.clone(), schema.name.clone());
        let v: serde_json::Value = serde_json::from_slice(&m.data).expect("message JSON");
        match m.channel.topic.as_str() {
            "/tf" => {
                for k in [
                    "parent_frame_id",
                    "child_frame_id",
                    "translation",
                    "rotation",
                ] {
                    assert!(v.get(k).is_some(), "{k} in {v}");
                }
                let q = &v["rotation"];
                let n: f64 = ["x", "y", "z", "w"]
                    .iter()
                    .map(|k| q[k].as_f64().expect("number").powi(2))
                    .sum();
                assert!((n - 1.0).abs() < 1e-6, "unit quaternion: {v}");
            }
            "/mission/log" => lines.push(v["message"].as_str().expect("message").to_string()),
            _ => {}
        }
    }
    assert_eq!(counts.values().sum::<u64>(), stats.message_count);
    for (topic, schema) in TOPICS {
        assert_eq!(
            schemas.get(topic).map(String::as_str),
            Some(schema),
            "{topic}"
        );
    }
    assert_eq!(counts.len(), TOPICS.len(), "{counts:?}");
    // 10 Hz samples over the mission (and the set-up before it).
    let samples = counts["/vehicle/state"] as f64;
    assert!(
        (samples - duration * 10.0).abs() < 10.0,
        "{samples} samples for {duration} s"
    );
    assert_eq!(counts["/mission/report"], 1);
    // Every sensor reading, at the sensors' rates (arm 100 Hz, AHRS 50 Hz, camera 10 Hz).
    assert!((counts["/sensors/arm"] as f64 - duration * 100.0).abs() < duration * 5.0);
    assert!(
        counts["/sensors/usbl"] > (duration / 2.0) as u64,
        "{counts:?}"
    );
    assert_eq!(counts["/runtime/tasks"], 3);
    assert!(
        lines.iter().any(|l| l.contains("ok    TakeObject()")),
        "{lines:?}"
    );
    assert_eq!(lines.last().map(String::as_str), Some("mission ok"));

    // The official Python reader, when installed (.ci/run installs it and requires it).
    let python = Command::new("python3")
        .args(["-c", "import mcap.reader"])
        .output()
        .is_ok_and(|o| o.status.success());
    if python {
        let o = Command::new("python3")
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_mcap.py"))
            .arg(&log)
            .output()
            .expect("python runs");
        assert!(o.status.success(), "{}", text(&o.stderr));
        let py: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
        for (topic, n) in &counts {
            let t = &py["topics"][topic];
            assert_eq!(t["count"].as_u64(), Some(*n), "{topic}: {t}");
            assert_eq!(t["schema"], schemas[topic].as_str());
            assert_eq!(t["message_encoding"], "json");
            assert_eq!(t["json"], true);
        }
        assert_eq!(
            py["statistics_message_count"].as_u64(),
            Some(stats.message_count)
        );
    } else if std::env::var_os("RAUVI_REQUIRE_PYTHON_MCAP").is_some() {
        panic!("the Python mcap package is required here (pip install mcap) but missing");
    } else {
        eprintln!(
            "NOTE: python3 with the mcap package is missing: only the mcap crate read the log"
        );
    }

    // inspect summarises it.
    let o = out(&["inspect", log.to_str().expect("utf-8")]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    assert!(s.contains("mission ok after"), "{s}");
    assert!(s.contains("/mission/log"), "{s}");
}

/// Starts a long run and waits until its log has grown past `bytes` (a few flushes).
fn start_long_run(log: &Path, bytes: u64) -> std::process::Child {
    let child = cli()
        .args(["run", "missions/object_recovery.mcl", "--limit", "3600"])
        .arg("--log")
        .arg(log)
        // A mission that does not end: no object to find, so SearchObject searches on.
        .args(["--scenario", "missions/scenarios/no_object.toml"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawns");
    let t0 = Instant::now();
    while std::fs::metadata(log).map_or(0, |m| m.len()) < bytes {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the log does not grow"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    child
}

fn signal(child: &std::process::Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(ok.success());
}

#[test]
fn ctrl_c_ends_the_run_with_its_report_and_a_complete_log() {
    let log = tmp("interrupted.mcap");
    let child = start_long_run(&log, 100_000);
    signal(&child, "-INT");
    let o = child.wait_with_output().expect("ends");
    assert_eq!(o.status.code(), Some(130), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("mission interrupted"),
        "{}",
        text(&o.stdout)
    );
    let i = out(&["inspect", log.to_str().expect("utf-8")]);
    assert_eq!(i.status.code(), Some(0), "{}", text(&i.stdout));
    assert!(text(&i.stdout).contains("mission interrupted after"));
}

#[test]
fn a_killed_run_leaves_a_log_readable_up_to_its_last_flush() {
    let log = tmp("killed.mcap");
    let mut child = start_long_run(&log, 100_000);
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    // A killed process cannot remove its iceoryx2 files: its domain is the first
    // `Domain::isolated("run")` of its pid.
    remove_domain(&blackboard::Domain::isolated_prefix("run", child.id(), 0));
    let bytes = std::fs::read(&log).expect("log");
    let mut n = 0;
    let mut last = 0;
    for m in mcap::MessageStream::new(&bytes).expect("the header is there") {
        match m {
            Ok(m) => {
                n += 1;
                last = last.max(m.log_time);
            }
            Err(_) => break,
        }
    }
    assert!(n > 100, "{n} messages readable");
    assert!(last > 1_000_000_000, "up to {last} ns");
    let i = out(&["inspect", log.to_str().expect("utf-8")]);
    assert_eq!(i.status.code(), Some(1), "{}", text(&i.stdout));
    let s = text(&i.stdout);
    assert!(
        s.contains("the file ends early") && s.contains("no end report"),
        "{s}"
    );
}

#[test]
fn bad_input_to_run_exits_2_with_the_reason() {
    let empty = tmp("empty.params.toml");
    std::fs::write(&empty, "").expect("write");
    let o = out(&[
        "run",
        "missions/object_recovery.mcl",
        "--no-log",
        "--params",
        empty.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("unbound parameters") && e.contains("SAFE_ALTITUDE"),
        "{e}"
    );

    let o = out(&[
        "run",
        "missions/object_recovery.mcl",
        "--no-log",
        "--scenario",
        "nope.toml",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("cannot read scenario nope.toml"));

    let bad = tmp("bad.toml");
    std::fs::write(&bad, "seed = 1\nseabed_depth = -3.0\n").expect("write");
    let o = out(&[
        "run",
        "missions/object_recovery.mcl",
        "--no-log",
        "--scenario",
        bad.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("scenario"), "{}", text(&o.stderr));

    let o = out(&[
        "run",
        "missions/object_recovery.mcl",
        "--no-log",
        "--limit",
        "-1",
    ]);
    assert_eq!(o.status.code(), Some(2));

    // A Mission Control System with no simulator on its domain says so.
    let lonely = format!("rvn{}_", std::process::id());
    let o = out(&[
        "node",
        "mcs",
        "missions/object_recovery.mcl",
        "--domain",
        &lonely,
        "--wait",
        "0.5",
        "--no-log",
    ]);
    remove_domain(&lonely);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("no simulator on domain"),
        "{}",
        text(&o.stderr)
    );

    let o = out(&["inspect", "missions/object_recovery.mcl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("not an MCAP file"),
        "{}",
        text(&o.stderr)
    );
}

const SHORT: &str = "mission {
  Vehicle(ON);
  Manipulator(ON);
  parallel { StationKeeping() } or { Timeout(TIME) };
  Vehicle(OFF)
}
";

/// Removes the iceoryx2 files of a test's domain.
fn remove_domain(prefix: &str) {
    blackboard::Domain::with_prefix(prefix)
        .expect("prefix")
        .remove_files();
}

/// `rauvi-cli node architectures` on `prefix`, once it says it is up.
fn architectures(prefix: &str) -> std::process::Child {
    node("architectures", prefix)
}

/// `rauvi-cli node PART` on `prefix`, once it says it is up.
fn node(part: &str, prefix: &str) -> std::process::Child {
    node_with(&[part, "--domain", prefix])
}

#[test]
fn a_mission_runs_with_the_architectures_in_another_process() {
    let prefix = format!("rvd{}_", std::process::id());
    let mission = tmp("short.mcl");
    std::fs::write(&mission, SHORT).expect("write");
    let mut arch = architectures(&prefix);
    let log = tmp("distributed.mcap");
    let o = out(&[
        "node",
        "mcs",
        mission.to_str().expect("utf-8"),
        "--param",
        "TIME=2",
        "--domain",
        &prefix,
        "--json",
        "--log",
        log.to_str().expect("utf-8"),
    ]);
    signal(&arch, "-INT");
    let status = arch.wait().expect("ends");
    remove_domain(&prefix);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON report");
    assert_eq!(report["outcome"], "ok");
    assert_eq!(report["realtime"], true);
    assert!(report["duration"].as_f64().expect("duration") >= 2.0);
    // The ground truth came over the simulator's blackboard: samples with the vehicle.
    assert!(report["navigation_error"]["samples"].as_u64().expect("n") > 10);
    assert_eq!(status.code(), Some(0), "the architectures stop on Ctrl-C");
    let bytes = std::fs::read(&log).expect("log");
    let n = mcap::MessageStream::new(&bytes)
        .expect("stream")
        .filter_map(Result::ok)
        .filter(|m| m.channel.topic == "/vehicle/state")
        .count();
    assert!(n > 10, "{n} vehicle states in the log");
}

#[test]
fn the_mission_fails_when_the_architectures_process_dies() {
    let prefix = format!("rvk{}_", std::process::id());
    let mission = tmp("long.mcl");
    std::fs::write(&mission, SHORT).expect("write");
    let mut arch = architectures(&prefix);
    let mcs = cli()
        .args(["node", "mcs"])
        .arg(&mission)
        .args(["--param", "TIME=60", "--domain", &prefix, "--no-log"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawns");
    std::thread::sleep(Duration::from_secs(2));
    arch.kill().expect("SIGKILL");
    arch.wait().expect("reaped");
    let o = mcs.wait_with_output().expect("ends");
    remove_domain(&prefix);
    let s = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{s}{}", text(&o.stderr));
    assert!(s.contains("dead"), "the fault is told: {s}");
    assert!(s.contains("fail  StationKeeping()"), "{s}");
}

#[test]
fn a_mission_runs_with_the_simulator_and_each_architecture_in_its_own_process() {
    let prefix = format!("rv4{}_", std::process::id());
    let mission = tmp("short4.mcl");
    std::fs::write(&mission, SHORT).expect("write");
    // The simulator first: the architectures take their time base from it.
    let mut parts = vec![node("sim", &prefix)];
    parts.push(node("vehicle", &prefix));
    parts.push(node("arm", &prefix));
    let o = out(&[
        "node",
        "mcs",
        mission.to_str().expect("utf-8"),
        "--param",
        "TIME=2",
        "--domain",
        &prefix,
        "--json",
        "--no-log",
    ]);
    for p in &parts {
        signal(p, "-INT");
    }
    let codes: Vec<Option<i32>> = parts
        .iter_mut()
        .map(|p| p.wait().expect("ends").code())
        .collect();
    remove_domain(&prefix);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON report");
    assert_eq!(report["outcome"], "ok");
    // The vehicle held station against the current through drivers on the wire: its
    // thrusters answered, the navigation followed the readings.
    let from = report["final_state"]["from_recovery"].as_f64().expect("m");
    assert!(from < 0.1, "{from} m from where it started holding");
    assert!(report["navigation_error"]["max"].as_f64().expect("m") < 0.1);
    assert_eq!(codes, [Some(0); 3]);
}

/// A `node mcs` whose standard output is read as it comes (a test waits for a line).
struct Watched {
    child: std::process::Child,
    out: std::sync::Arc<std::sync::Mutex<String>>,
    reader: std::thread::JoinHandle<()>,
}

impl Watched {
    fn spawn(mut command: Command) -> Self {
        use std::io::BufRead;
        let mut child = command
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawns");
        let stdout = child.stdout.take().expect("stdout");
        let out = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
        let o = out.clone();
        let reader = std::thread::spawn(move || {
            for line in std::io::BufReader::new(stdout)
                .lines()
                .map_while(Result::ok)
            {
                let mut o = o.lock().unwrap_or_else(|p| p.into_inner());
                o.push_str(&line);
                o.push('\n');
            }
        });
        Self { child, out, reader }
    }

    /// Whether `text` was printed within `secs`.
    fn printed(&self, text: &str, secs: u64) -> bool {
        let deadline = Instant::now() + Duration::from_secs(secs);
        while Instant::now() < deadline {
            if self
                .out
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .contains(text)
            {
                return true;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        false
    }

    /// Its exit code, standard output and error, killed after `secs`.
    fn finish(self, secs: u64) -> (Option<i32>, String, String) {
        let o = output_within(self.child, secs);
        let _ = self.reader.join();
        let out = self.out.lock().unwrap_or_else(|p| p.into_inner()).clone();
        (o.status.code(), out, text(&o.stderr))
    }
}

/// Waits for `child` (its output piped), killing it after `secs` (a hung process fails the
/// test instead of hanging the suite).
fn output_within(child: std::process::Child, secs: u64) -> Output {
    let pid = child.id().to_string();
    std::thread::spawn(move || {
        std::thread::sleep(Duration::from_secs(secs));
        let _ = Command::new("kill")
            .args(["-9", &pid])
            .stderr(Stdio::null())
            .status();
    });
    child.wait_with_output().expect("ends")
}

/// A free loopback port for a Zenoh endpoint.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

/// `rauvi-cli node ARGS…`, once it says it is up.
fn node_with(args: &[&str]) -> std::process::Child {
    let mut c = cli();
    c.arg("node").args(args);
    up(c)
}

/// Spawns `command` (a `rauvi-cli node …`) and returns once it says it is up.
fn up(mut command: Command) -> std::process::Child {
    use std::io::BufRead;
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawns");
    let stdout = child.stdout.take().expect("stdout");
    let mut lines = std::io::BufReader::new(stdout).lines();
    let first = lines.next().expect("a line").expect("utf-8");
    assert!(first.contains(" up on domain"), "{first}");
    std::thread::spawn(move || for _ in lines {});
    child
}

/// `node mcs ARGS… --domain B --json --no-log` on two "hosts": domain A (the simulator,
/// bridged, and the vehicle) and B (the arm, bridged, and the MCS), joined only by Zenoh on
/// loopback. Returns the MCS's output and the other parts' (stopped with Ctrl-C after it).
fn mcs_on_two_hosts(tag: &str, args: &[&str]) -> (Output, Vec<Output>) {
    let (a, b) = (
        format!("{tag}a{}_", std::process::id()),
        format!("{tag}b{}_", std::process::id()),
    );
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    // A namespace of the test's own: another test's peer on a reused port hears nothing.
    let ns = format!("{tag}{}", std::process::id());
    let mut parts = vec![node_with(&[
        "sim",
        "--domain",
        &a,
        "--zenoh-listen",
        &endpoint,
        "--zenoh-namespace",
        &ns,
    ])];
    parts.push(node_with(&["vehicle", "--domain", &a]));
    parts.push(node_with(&[
        "arm",
        "--domain",
        &b,
        "--zenoh-connect",
        &endpoint,
        "--zenoh-namespace",
        &ns,
    ]));
    let mut all = vec!["node", "mcs"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--domain", &b, "--json", "--no-log"]);
    let o = out(&all);
    for p in &parts {
        signal(p, "-INT");
    }
    let outputs = parts
        .into_iter()
        .map(|p| p.wait_with_output().expect("ends"))
        .collect();
    remove_domain(&a);
    remove_domain(&b);
    (o, outputs)
}

#[test]
fn a_mission_runs_across_two_hosts_joined_only_by_zenoh() {
    // Host A: the simulator (bridged) and the vehicle; host B: the arm (bridged) and the MCS.
    let mission = tmp("short_hosts.mcl");
    std::fs::write(&mission, SHORT).expect("write");
    let path = mission.to_str().expect("utf-8");
    let (o, outputs) = mcs_on_two_hosts("rz", &[path, "--param", "TIME=3"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON report");
    assert_eq!(report["outcome"], "ok", "{report}");
    // The truth crossed (samples of the vehicle) and the vehicle held station on host A.
    assert!(report["navigation_error"]["samples"].as_u64().expect("n") > 10);
    let from = report["final_state"]["from_recovery"].as_f64().expect("m");
    assert!(from < 0.1, "{from} m from where it started holding");
    // The MCS's host is bridged by the arm's node: the report says the clock offset that
    // gateway measured to the simulator's host.
    let notes: Vec<&str> = report["notes"]
        .as_array()
        .expect("notes")
        .iter()
        .filter_map(|n| n.as_str())
        .collect();
    assert!(
        notes.iter().any(|n| n.contains("clock offset")),
        "{notes:?}"
    );
    for (i, o) in outputs.iter().enumerate() {
        assert_eq!(o.status.code(), Some(0), "part {i}: {}", text(&o.stderr));
    }
}

#[test]
fn a_link_cut_for_five_seconds_fails_the_running_primitive_through_the_missions_structure() {
    let (a, b) = (
        format!("rca{}_", std::process::id()),
        format!("rcb{}_", std::process::id()),
    );
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let mission = tmp("cut_hosts.mcl");
    std::fs::write(&mission, SHORT).expect("write");
    // Host A's link is a gateway of its own, so that it can be killed alone.
    let ns = format!("rc{}", std::process::id());
    let gateway = || {
        node_with(&[
            "gateway",
            "--domain",
            &a,
            "--zenoh-listen",
            &endpoint,
            "--zenoh-namespace",
            &ns,
        ])
    };
    let mut link = gateway();
    let mut parts = vec![node_with(&["sim", "--domain", &a])];
    parts.push(node_with(&["vehicle", "--domain", &a]));
    parts.push(node_with(&[
        "arm",
        "--domain",
        &b,
        "--zenoh-connect",
        &endpoint,
        "--zenoh-namespace",
        &ns,
    ]));
    let mut c = cli();
    c.args(["node", "mcs"])
        .arg(&mission)
        .args(["--param", "TIME=20", "--domain", &b, "--no-log"]);
    let mcs = Watched::spawn(c);
    // Cut once the primitive runs (a loaded machine may take long to start the mission).
    assert!(
        mcs.printed("start StationKeeping()", 60),
        "the mission started"
    );
    std::thread::sleep(Duration::from_secs(1));
    link.kill().expect("SIGKILL");
    link.wait().expect("reaped");
    let cut = std::time::Instant::now();
    std::thread::sleep(Duration::from_secs(5));
    let mut link = gateway();
    let (code, s, err) = mcs.finish(60);
    let ended = cut.elapsed();
    signal(&link, "-INT");
    let _ = link.wait();
    for p in &parts {
        signal(p, "-INT");
    }
    let codes: Vec<Option<i32>> = parts
        .into_iter()
        .map(|p| p.wait_with_output().expect("ends").status.code())
        .collect();
    remove_domain(&a);
    remove_domain(&b);
    assert_eq!(code, Some(1), "{s}{err}");
    assert!(s.contains("silent"), "the lost link is told: {s}");
    assert!(s.contains("fail  StationKeeping()"), "{s}");
    // It failed through the mission's structure, long before the mission's own 20 s.
    assert!(ended < Duration::from_secs(12), "{ended:?}");
    assert_eq!(codes, [Some(0); 3], "every part outlives the cut");
}

#[test]
fn the_object_recovery_mission_runs_across_two_hosts_and_brings_the_object_back() {
    // The paper's Fig. 5 mission (its corrected loop): simulator and vehicle on host A, the
    // arm and the MCS on host B, joined only by Zenoh; about 190 s of wall-clock time.
    let (o, _) = mcs_on_two_hosts("rf", &["missions/object_recovery.mcl"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON report");
    assert_eq!(report["outcome"], "ok", "{report}");
    assert_eq!(report["final_state"]["object_held"], true, "{report}");
}

/// The simulator's true depth on domain `prefix`, if its truth is there.
fn true_depth(prefix: &str) -> Option<f64> {
    use blackboard::schema::{SIM, TRUTH};
    let domain = blackboard::Domain::with_prefix(prefix).ok()?;
    let r = blackboard::BoardReader::open(domain.node("probe").ok()?, SIM, TRUTH, u64::MAX).ok()?;
    let read = r.read(0);
    (read.header().seq > 0).then(|| read.value().position[2])
}

/// Holds at 4 m (altitude 8 m over the 12 m seabed) while the executive is heard.
const HOLD_WATCHED: &str = "mission {
  Vehicle(ON);
  parallel { SurfaceOnLostLink(2) } or { KeepAltitude(8) } or { Timeout(60) };
  Vehicle(OFF)
}
";

#[test]
fn a_vehicle_cut_off_from_its_executive_surfaces_on_its_own_when_the_mission_says_so() {
    let (a, b) = (
        format!("rsa{}_", std::process::id()),
        format!("rsb{}_", std::process::id()),
    );
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    // The vehicle starts at 4 m.
    let nominal = std::fs::read_to_string(root().join("missions/scenarios/nominal.toml"))
        .expect("the nominal scenario");
    let deep = nominal.replace("start = [0.0, 0.0, 0.3]", "start = [0.0, 0.0, 4.0]");
    assert_ne!(deep, nominal);
    let scenario = tmp("deep.toml");
    std::fs::write(&scenario, deep).expect("write");
    let mission = tmp("hold_watched.mcl");
    std::fs::write(&mission, HOLD_WATCHED).expect("write");
    let ns = format!("rs{}", std::process::id());
    let mut link = node_with(&[
        "gateway",
        "--domain",
        &a,
        "--zenoh-listen",
        &endpoint,
        "--zenoh-namespace",
        &ns,
    ]);
    let scenario = scenario.to_str().expect("utf-8");
    let mut parts = vec![node_with(&["sim", "--domain", &a, "--scenario", scenario])];
    parts.push(node_with(&["vehicle", "--domain", &a]));
    parts.push(node_with(&[
        "arm",
        "--domain",
        &b,
        "--zenoh-connect",
        &endpoint,
        "--zenoh-namespace",
        &ns,
    ]));
    let mut c = cli();
    c.args(["node", "mcs"])
        .arg(&mission)
        .args(["--domain", &b, "--no-log"]);
    let mcs = Watched::spawn(c);
    assert!(
        mcs.printed("start KeepAltitude(8)", 60),
        "the mission started"
    );
    std::thread::sleep(Duration::from_secs(4));
    let before = true_depth(&a).expect("the truth");
    // The link is cut for good: the executive cannot tell the vehicle anything.
    link.kill().expect("SIGKILL");
    link.wait().expect("reaped");
    let cut = Instant::now();
    let mut surfaced = None;
    while cut.elapsed() < Duration::from_secs(40) {
        if true_depth(&a).is_some_and(|d| d < 0.5) {
            surfaced = Some(cut.elapsed());
            break;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let (code, s, err) = mcs.finish(90);
    for p in &parts {
        signal(p, "-INT");
    }
    for p in parts {
        let _ = p.wait_with_output();
    }
    remove_domain(&a);
    remove_domain(&b);
    assert!(
        before > 3.0,
        "held at depth while the executive was heard: {before} m"
    );
    assert!(
        surfaced.is_some(),
        "the vehicle surfaced by itself after the cut; the MCS said: {s}"
    );
    // On the MCS's side, the vehicle fell silent and the mission failed through its structure.
    assert_eq!(code, Some(1), "{s}{err}");
    assert!(s.contains("silent"), "{s}");
}

/// One HTTP request to `127.0.0.1:port` (the HMI): its status and body; `None` if nothing
/// answers there yet.
fn http(port: u16, method: &str, path: &str, body: Option<&str>) -> Option<(u16, String)> {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(10))).ok()?;
    let body = body.unwrap_or("");
    let request = format!(
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    );
    s.write_all(request.as_bytes()).ok()?;
    let mut answer = String::new();
    let _ = s.read_to_string(&mut answer);
    let code = answer.split(' ').nth(1)?.parse().ok()?;
    let body = answer.split_once("\r\n\r\n").map(|(_, b)| b.to_owned())?;
    Some((code, body))
}

/// What `GET /api/run/events` says within `within`.
fn events_for(port: u16, within: Duration) -> String {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).expect("the HMI answers");
    s.set_read_timeout(Some(Duration::from_millis(200)))
        .expect("timeout");
    s.write_all(b"GET /api/run/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        .expect("request");
    let (mut all, mut buf) = (Vec::new(), [0u8; 65536]);
    let deadline = std::time::Instant::now() + within;
    while std::time::Instant::now() < deadline {
        match s.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => all.extend_from_slice(&buf[..n]),
            Err(_) => {}
        }
    }
    text(&all)
}

/// `rauvi-cli hmi --attach ARGS…` on a free port, once it answers.
fn attached_hmi(args: &[&str]) -> (std::process::Child, u16) {
    let port = free_port();
    let child = cli()
        .args(["hmi", "--attach", "--listen", &format!("127.0.0.1:{port}")])
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawns");
    let up = (0..200).any(|_| {
        std::thread::sleep(Duration::from_millis(50));
        http(port, "GET", "/api/run", None).is_some_and(|(c, _)| c == 200)
    });
    assert!(up, "the attached HMI answers");
    (child, port)
}

/// The HMI's `GET /api/run`.
fn run_state(port: u16) -> serde_json::Value {
    let (code, body) = http(port, "GET", "/api/run", None).expect("the HMI answers");
    assert_eq!(code, 200, "{body}");
    serde_json::from_str(&body).expect("JSON")
}

#[test]
fn an_hmi_on_the_surface_attaches_read_only_and_commands_only_with_the_operators_token() {
    let tag = std::process::id();
    let (v, s1, s2) = (
        format!("rhv{tag}_"),
        format!("rhs{tag}_"),
        format!("rht{tag}_"),
    );
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let token = tmp("operator.token");
    std::fs::write(&token, "a3f9c0de5b7e41d2-operator\n").expect("write");
    let token = token.to_str().expect("utf-8");
    let mission = tmp("attach.mcl");
    std::fs::write(&mission, SHORT).expect("write");
    // The vehicle's host: its architectures (bridged, with the operator's token) and the MCS.
    let ns = format!("rh{tag}");
    let arch = node_with(&[
        "architectures",
        "--domain",
        &v,
        "--zenoh-listen",
        &endpoint,
        "--zenoh-namespace",
        &ns,
        "--operator-token-file",
        token,
    ]);
    let mcs = cli()
        .args(["node", "mcs"])
        .arg(&mission)
        .args(["--param", "TIME=60", "--domain", &v, "--no-log"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawns");
    // The surface station: an HMI without the token, attached over Zenoh.
    let (ro, ro_port) = attached_hmi(&[
        "--domain",
        &s1,
        "--zenoh-connect",
        &endpoint,
        "--zenoh-namespace",
        &ns,
    ]);
    let st = run_state(ro_port);
    assert_eq!(st["attached"]["domain"], s1.as_str(), "{st}");
    assert_eq!(st["attached"]["commands"], false, "{st}");
    let running = (0..300).any(|_| {
        std::thread::sleep(Duration::from_millis(100));
        let st = run_state(ro_port);
        st["state"] == "running" && st["t"].as_f64().is_some_and(|t| t > 3.0)
    });
    assert!(
        running,
        "the mission's view crosses: {}",
        run_state(ro_port)
    );
    let seen = events_for(ro_port, Duration::from_millis(1500));
    assert!(
        seen.contains("event: start") && seen.contains("digraph"),
        "{seen}"
    );
    assert!(seen.contains("event: sample"), "{seen}");
    assert!(seen.contains("start StationKeeping()"), "{seen}");
    assert!(seen.contains("event: marking"), "{seen}");
    // Read-only: no command, no run of its own.
    let (code, body) = http(
        ro_port,
        "POST",
        "/api/run/command",
        Some(r#"{"command":"abort"}"#),
    )
    .expect("answers");
    assert_eq!(code, 403, "{body}");
    assert!(body.contains("read-only"), "{body}");
    let (code, body) = http(
        ro_port,
        "POST",
        "/api/run",
        Some(r#"{"source":"mission { Vehicle(ON) }"}"#),
    )
    .expect("answers");
    assert_eq!(code, 409, "{body}");

    // A second HMI, late and with the token: it gets the story, and its abort reaches the MCS.
    let (op, op_port) = attached_hmi(&[
        "--domain",
        &s2,
        "--zenoh-connect",
        &endpoint,
        "--zenoh-namespace",
        &ns,
        "--operator-token-file",
        token,
    ]);
    let told = (0..100).any(|_| {
        std::thread::sleep(Duration::from_millis(100));
        run_state(op_port)["state"] == "running"
    });
    assert!(
        told,
        "the late HMI is told the story: {}",
        run_state(op_port)
    );
    let story = events_for(op_port, Duration::from_millis(800));
    assert!(
        story.contains("start StationKeeping()") && story.contains("digraph"),
        "{story}"
    );
    let (code, body) = http(
        op_port,
        "POST",
        "/api/run/command",
        Some(r#"{"command":"abort"}"#),
    )
    .expect("answers");
    assert_eq!(code, 200, "{body}");
    let o = output_within(mcs, 60);
    let out = text(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(3),
        "aborted: {out}{}",
        text(&o.stderr)
    );
    assert!(out.contains("operator hmi: Abort"), "{out}");
    let ended = (0..100).any(|_| {
        std::thread::sleep(Duration::from_millis(100));
        let st = run_state(ro_port);
        st["state"] == "ended" && st["outcome"] == "aborted"
    });
    assert!(
        ended,
        "the read-only HMI sees the end: {}",
        run_state(ro_port)
    );
    for p in [&ro, &op, &arch] {
        signal(p, "-INT");
    }
    for p in [ro, op, arch] {
        let _ = p.wait_with_output();
    }
    for d in [&v, &s1, &s2] {
        remove_domain(d);
    }
}

/// Two network namespaces joined by a veth pair, deleted (with the pair) on drop.
struct Namespaces {
    names: [String; 2],
}

impl Namespaces {
    /// `a` at 10.213.7.1 and `b` at 10.213.7.2 on a /30, each end's egress limited to `rate`
    /// by `tc … tbf`; `None` where namespaces cannot be made (not root, no iproute2).
    fn new(a: &str, b: &str, rate: &str) -> Option<Self> {
        let ip = |args: &[&str]| {
            Command::new("ip")
                .args(args)
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success())
        };
        if !ip(&["netns", "add", a]) {
            return None;
        }
        let ns = Self {
            names: [a.to_owned(), b.to_owned()],
        };
        let (va, vb) = (format!("{a}v"), format!("{b}v"));
        let steps: Vec<Vec<&str>> = vec![
            vec!["netns", "add", b],
            vec!["link", "add", &va, "type", "veth", "peer", "name", &vb],
            vec!["link", "set", &va, "netns", a],
            vec!["link", "set", &vb, "netns", b],
            vec!["-n", a, "addr", "add", "10.213.7.1/30", "dev", &va],
            vec!["-n", b, "addr", "add", "10.213.7.2/30", "dev", &vb],
            vec!["-n", a, "link", "set", &va, "up"],
            vec!["-n", b, "link", "set", &vb, "up"],
            vec!["-n", a, "link", "set", "lo", "up"],
            vec!["-n", b, "link", "set", "lo", "up"],
        ];
        for step in &steps {
            assert!(ip(step), "ip {}", step.join(" "));
        }
        for (n, dev) in [(a, &va), (b, &vb)] {
            let ok = Command::new("ip")
                .args([
                    "netns", "exec", n, "tc", "qdisc", "add", "dev", dev, "root", "tbf",
                ])
                .args(["rate", rate, "burst", "4kb", "latency", "500ms"])
                .status()
                .is_ok_and(|s| s.success());
            assert!(ok, "tc tbf on {dev}");
        }
        Some(ns)
    }

    /// `rauvi-cli` run inside namespace `n`.
    fn cli(&self, n: usize) -> Command {
        let mut c = Command::new("ip");
        c.args([
            "netns",
            "exec",
            &self.names[n],
            env!("CARGO_BIN_EXE_rauvi-cli"),
        ])
        .current_dir(root());
        c
    }
}

impl Drop for Namespaces {
    fn drop(&mut self) {
        for n in &self.names {
            let _ = Command::new("ip").args(["netns", "del", n]).status();
        }
    }
}

#[test]
fn a_mission_runs_over_a_rate_limited_link_between_two_network_namespaces() {
    // The vehicle (its architectures) in one namespace, the MCS in another, joined only by a
    // veth pair limited to 256 kbit/s each way: addresses inside the namespaces only.
    let tag = std::process::id() % 100_000;
    let Some(ns) = Namespaces::new(&format!("rvn{tag}"), &format!("rsn{tag}"), "256kbit") else {
        eprintln!("skipped: network namespaces need root and iproute2");
        return;
    };
    let (v, s) = (format!("rnv{tag}_"), format!("rns{tag}_"));
    let mission = tmp("netns.mcl");
    std::fs::write(&mission, SHORT).expect("write");
    let mut vehicle = ns.cli(0);
    vehicle.args(["node", "architectures", "--domain", &v]);
    vehicle.args(["--zenoh-listen", "tcp/10.213.7.1:7447"]);
    let vehicle = up(vehicle);
    let started = std::time::Instant::now();
    let o = ns
        .cli(1)
        .args(["node", "mcs"])
        .arg(&mission)
        .args(["--param", "TIME=10", "--domain", &s, "--json", "--no-log"])
        .args(["--zenoh-connect", "tcp/10.213.7.1:7447"])
        .output()
        .expect("runs");
    let wall = started.elapsed();
    signal(&vehicle, "-INT");
    let v_out = vehicle.wait_with_output().expect("ends");
    drop(ns);
    remove_domain(&v);
    remove_domain(&s);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON report");
    assert_eq!(report["outcome"], "ok", "{report}");
    let from = report["final_state"]["from_recovery"].as_f64().expect("m");
    assert!(from < 0.2, "{from} m from where it started holding");
    let notes: Vec<&str> = report["notes"]
        .as_array()
        .expect("notes")
        .iter()
        .filter_map(|n| n.as_str())
        .collect();
    assert!(
        notes.iter().any(|n| n.contains("clock offset")),
        "{notes:?}"
    );
    let link = notes
        .iter()
        .find(|n| n.starts_with("zenoh gateway:"))
        .expect("the link's counts");
    eprintln!(
        "over 256 kbit/s, {:.1} s of wall-clock time: {link}",
        wall.as_secs_f64()
    );
    assert_eq!(v_out.status.code(), Some(0), "{}", text(&v_out.stderr));
}
