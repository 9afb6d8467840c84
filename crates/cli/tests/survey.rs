//! The survey stage end to end through the CLI: a survey run records images, `mosaic`
//! builds the mosaic from its log, `target` finds the object on it, `instantiate` makes the
//! intervention of the XML, and the intervention takes the object in the same world. And
//! the bad inputs of `seabed`, `mosaic` and `target`.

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

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rauvi-survey-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("dir");
    d
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8")
}

#[test]
fn survey_mosaic_target_intervention_closes_the_loop() {
    let d = dir("loop");
    let log = d.join("survey.mcap");
    // A 3 m × 3 m survey around the object (the default area is 8 m × 6 m).
    let mut args = vec!["run", "missions/survey.mcl", "--log", s(&log)];
    args.extend(SMALL_AREA);
    let o = cli(&args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    let m = d.join("mosaic");
    let o = cli(&["mosaic", s(&log), "-o", s(&m)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(m.join("report.json")).expect("report"))
            .expect("json");
    let q = &report["quality"];
    let reg = q["registration_rms_px"].as_f64().expect("registration");
    let nav = q["navigation_rms_px"].as_f64().expect("navigation");
    eprintln!(
        "registration {reg:.2} px, navigation alone {nav:.2} px, {}",
        text(&o.stdout)
    );
    assert!(reg <= 2.0, "{reg}");
    assert!(reg < nav, "{reg} against {nav}");
    assert!(
        report["coverage"].as_f64().expect("coverage") >= 0.95,
        "{}",
        report["coverage"]
    );
    assert!(report["pairs_accepted"].as_u64().expect("pairs") > 0);
    let xml = d.join("target.xml");
    let o = cli(&["target", s(&m), "--size", "0.3,0.19", "-o", s(&xml)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // The target on the mosaic, in the mission frame: within 5 cm and 5° of the object.
    let hmi = std::fs::read_to_string(&xml).expect("xml");
    let i = mcl::hmi::parse_intervention("target.xml", &hmi).expect("Fig. 4 XML");
    let g: mcl::hmi::Georef =
        toml::from_str(&std::fs::read_to_string(m.join("georef.toml")).expect("georef"))
            .expect("toml");
    let (n, e) = g.to_world(i.target_centroid_px);
    assert!((n - 12.0).hypot(e + 4.0) < 0.05, "({n}, {e})");
    let heading = -0.26625f64.to_degrees();
    let off = (i.target_orientation_deg - heading + 90.0).rem_euclid(180.0) - 90.0;
    assert!(
        off.abs() < 5.0,
        "{} against {heading}",
        i.target_orientation_deg
    );
    let mission = d.join("mission.mcl");
    let o = cli(&[
        "instantiate",
        "--hmi",
        s(&xml),
        "--template",
        "missions/object_recovery.mcl",
        "--georef",
        s(&m.join("georef.toml")),
        "--params",
        "missions/object_recovery.params.toml",
        "-o",
        s(&mission),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = cli(&["run", s(&mission), "--no-log"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stdout));
    assert!(
        text(&o.stdout).contains("held by the jaws"),
        "{}",
        text(&o.stdout)
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// The survey's parameters for a 3 m × 3 m area around the default object.
const SMALL_AREA: [&str; 8] = [
    "--param",
    "NORTH_MIN=10.5",
    "--param",
    "EAST_MIN=-5.5",
    "--param",
    "NORTH_MAX=13.5",
    "--param",
    "EAST_MAX=-2.5",
];

/// `campaign missions/survey.mcl --intervention missions/object_recovery.mcl` over one
/// world of the small area, into `out`, with `extra` options.
fn loop_campaign(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "campaign",
        "missions/survey.mcl",
        "--intervention",
        "missions/object_recovery.mcl",
        "--worlds",
        "1",
        "--out",
        s(out),
    ];
    args.extend(extra);
    args.extend(SMALL_AREA);
    cli(&args)
}

#[test]
fn a_survey_loop_campaign_takes_each_world_through_every_stage() {
    let d = dir("loop-campaign");
    let out = d.join("camp");
    let o = loop_campaign(
        &out,
        &[
            "--seed",
            "3",
            "--vary",
            "offset=0:0.5",
            "--vary",
            "current=0:0.1",
            "--min-success",
            "1",
        ],
    );
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}{}", text(&o.stderr));
    assert!(stdout.contains("success 1/1 (100.0 %)"), "{stdout}");
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("campaign.json")).expect("campaign.json"),
    )
    .expect("JSON");
    let f = &v["summary"]["figures"];
    let reg = f["registration_px"]["max"].as_f64().expect("registration");
    let nav = f["navigation_px"]["max"].as_f64().expect("navigation");
    assert!(reg <= 2.0 && reg < nav, "{f}");
    assert!(
        f["target_off_m"]["max"].as_f64().expect("off") < 0.05,
        "{f}"
    );
    assert!(
        f["target_off_deg"]["max"].as_f64().expect("deg") < 5.0,
        "{f}"
    );
    let w = &v["campaign"]["results"][0];
    assert!(
        w["figures"]["survey_s"].as_f64().expect("survey") > 0.0,
        "{w}"
    );
    assert!(
        w["figures"]["intervention_s"]
            .as_f64()
            .expect("intervention")
            > 0.0,
        "{w}"
    );
    assert!(w["object_held"].as_bool().expect("held"), "{w}");
    // A world that succeeded leaves no products behind.
    assert!(!out.join("world-0000").exists());

    // A target the operator would not find on the mosaic: the world fails at that stage,
    // says so, and keeps its scenario and products.
    let out = d.join("camp-miss");
    let o = loop_campaign(
        &out,
        &[
            "--vary",
            "offset=off",
            "--vary",
            "current=off",
            "--target-size",
            "1.2,0.8",
            "--no-logs",
        ],
    );
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}{}", text(&o.stderr));
    assert!(stdout.contains("success 0/1 (0.0 %)"), "{stdout}");
    assert!(
        stdout.contains("target: no bright region of about 1.2 × 0.8 m"),
        "{stdout}"
    );
    // The command that runs it again goes through every stage.
    assert!(stdout.contains("rauvi-cli mosaic"), "{stdout}");
    assert!(stdout.contains("rauvi-cli instantiate"), "{stdout}");
    assert!(out.join("world-0000.toml").exists());
    assert!(out.join("world-0000").join("mosaic.png").exists());
    assert!(!out.join("world-0000").join("survey.mcap").exists());
    // Bad sizes are refused before anything runs.
    let o = cli(&[
        "campaign",
        "missions/survey.mcl",
        "--intervention",
        "missions/object_recovery.mcl",
        "--target-size",
        "0.3",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("--target-size"),
        "{}",
        text(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn seabed_writes_the_ortho_image_and_refuses_bad_areas() {
    let d = dir("seabed");
    let o = cli(&["seabed", "--area", "11,-5,13,-3", "-o", s(&d)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let img = image::open(d.join("seabed.png")).expect("png").to_luma8();
    assert_eq!(img.dimensions(), (400, 400));
    let g: mcl::hmi::Georef =
        toml::from_str(&std::fs::read_to_string(d.join("georef.toml")).expect("georef"))
            .expect("toml");
    assert!((g.metres_per_pixel - 0.005).abs() < 1e-12);
    // The object is drawn where it lies: bright at (12, -4).
    let x = ((-4.0 - g.origin_east) / g.metres_per_pixel).round() as u32;
    let y = ((g.origin_north - 12.0) / g.metres_per_pixel).round() as u32;
    let bright = (0..5)
        .map(|k| img.get_pixel(x - 4 + 2 * k, y)[0] as u32)
        .sum::<u32>()
        / 5;
    assert!(bright > 200, "{bright}");
    for (area, says) in [
        ("13,-5,11,-3", "maxima above the minima"),
        ("0,0,1", "NORTH_MIN"),
        ("-100,-100,100,100", "Mpx"),
    ] {
        let o = cli(&["seabed", "--area", area, "-o", s(&d.join("x"))]);
        assert_eq!(o.status.code(), Some(2), "{area}");
        assert!(
            text(&o.stderr).contains(says),
            "{area}: {}",
            text(&o.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A log with these messages on these topics (JSON).
fn log_with(path: &Path, messages: &[(&str, u64, serde_json::Value)]) {
    let f = std::fs::File::create(path).expect("create");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(f)).expect("writer");
    let mut ids = std::collections::BTreeMap::new();
    for (topic, t, v) in messages {
        let id = *ids.entry(*topic).or_insert_with(|| {
            let sid = w.add_schema(topic, "jsonschema", b"{}").expect("schema");
            w.add_channel(sid, topic, "json", &std::collections::BTreeMap::new())
                .expect("channel")
        });
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: id,
                sequence: 0,
                log_time: *t,
                publish_time: *t,
            },
            v.to_string().as_bytes(),
        )
        .expect("write");
    }
    w.finish().expect("finish");
}

#[test]
fn mosaic_refuses_logs_it_cannot_use_and_writes_nothing() {
    let d = dir("bad");
    let out = d.join("out");
    let not = d.join("not.mcap");
    std::fs::write(&not, "hello").expect("write");
    let nav = serde_json::json!({
        "seq": 0,
        "camera": { "intrinsics": { "width": 640, "height": 480, "f": 457.0, "cx": 320.0, "cy": 240.0, "k": [0.0, 0.0] }, "mount": [0.3, 0.0, 0.5] },
        "navigation": { "position": [12.0, -4.0, 9.5], "rpy": [0.0, 0.0, 0.0], "position_sigma": [0.03, 0.03, 0.01], "altitude": 2.5, "usbl": true, "valid": true },
    });
    let no_images = d.join("no_images.mcap");
    log_with(&no_images, &[("/camera/navigation", 1, nav.clone())]);
    let no_nav = d.join("no_nav.mcap");
    let corrupt =
        serde_json::json!({ "format": "jpeg", "data": "bm90IGEganBlZw==", "frame_id": "camera" });
    log_with(&no_nav, &[("/camera/image", 1, corrupt.clone())]);
    let all_corrupt = d.join("corrupt.mcap");
    log_with(
        &all_corrupt,
        &[
            ("/camera/image", 1, corrupt),
            ("/camera/navigation", 1, nav),
        ],
    );
    for (log, code, says) in [
        (&not, 2, "not an MCAP file"),
        (&no_images, 2, "no camera images"),
        (&no_nav, 2, "no navigation"),
        (&all_corrupt, 2, "corrupt bytes"),
        (&d.join("missing.mcap"), 2, "cannot read"),
    ] {
        let o = cli(&["mosaic", s(log), "-o", s(&out)]);
        assert_eq!(
            o.status.code(),
            Some(code),
            "{}: {}",
            log.display(),
            text(&o.stderr)
        );
        assert!(
            text(&o.stderr).contains(says),
            "{}: {}",
            log.display(),
            text(&o.stderr)
        );
        assert!(!out.exists(), "nothing written for {}", log.display());
    }
    // No target of that size on a mosaic of plain sand.
    let m = d.join("m");
    std::fs::create_dir_all(&m).expect("dir");
    image::GrayImage::from_pixel(300, 300, image::Luma([100u8]))
        .save(m.join("mosaic.png"))
        .expect("png");
    std::fs::write(
        m.join("georef.toml"),
        "origin_north = 13.0\norigin_east = -5.0\nmetres_per_pixel = 0.005\n",
    )
    .expect("georef");
    let o = cli(&["target", s(&m), "--size", "0.3,0.19"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("no bright region"),
        "{}",
        text(&o.stderr)
    );
    let o = cli(&["target", s(&m), "--size", "0.3"]);
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&d);
}
