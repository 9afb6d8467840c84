//! The page in a real headless Chromium (Debian's `chromium`, installed by `.ci/run`; never a
//! downloaded browser): the page loads and lists the shipped missions from the API; a link
//! that names a mission and asks for its verification shows it proved, and a broken one's
//! diagnostics. Screenshots go to `target/hmi-screenshots/` as artefacts. Chromium talks only
//! to the loopback server this test starts; its background networking is off.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The installed Chromium, or `None` (then the test says so; in CI it fails).
fn chromium() -> Option<PathBuf> {
    ["/usr/bin/chromium", "/usr/bin/chromium-headless-shell"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.is_file())
}

/// Loads `url` in a fresh headless Chromium, gives its scripts `budget_ms` of virtual time,
/// saves a screenshot as `shot` and returns the DOM.
fn dump(browser: &PathBuf, url: &str, budget_ms: u32, shot: &str) -> String {
    let profile =
        std::env::temp_dir().join(format!("rauvi-hmi-chromium-{}-{shot}", std::process::id()));
    let _ = std::fs::remove_dir_all(&profile);
    let shots = root().join("target/hmi-screenshots");
    std::fs::create_dir_all(&shots).expect("screenshot dir");
    let common = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--window-size=1280,900",
    ];
    let run = |extra: &[String]| {
        let out = Command::new(browser)
            .args(common)
            .arg(format!("--user-data-dir={}", profile.display()))
            .arg(format!("--virtual-time-budget={budget_ms}"))
            .args(extra)
            .arg(url)
            .output()
            .expect("chromium runs");
        assert!(
            out.status.success(),
            "chromium: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let dom = run(&["--dump-dom".to_owned()]);
    let png = shots.join(format!("{shot}.png"));
    run(&[format!("--screenshot={}", png.display())]);
    let _ = std::fs::remove_dir_all(&profile);
    dom
}

/// The HMI on a loopback port, served by the runtime returned (the server stops with it).
fn serve(
    mosaic: Option<PathBuf>,
    logs: Option<PathBuf>,
) -> (tokio::runtime::Runtime, std::net::SocketAddr) {
    serve_config(hmi::Config {
        root: root(),
        mosaic,
        token: None,
        logs,
        attach: None,
    })
}

fn serve_config(config: hmi::Config) -> (tokio::runtime::Runtime, std::net::SocketAddr) {
    let rt = tokio::runtime::Runtime::new().expect("runtime");
    let listener = rt
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .expect("bind");
    let addr = listener.local_addr().expect("addr");
    rt.spawn(async move {
        axum::serve(listener, hmi::router(config))
            .await
            .expect("serve");
    });
    (rt, addr)
}

#[test]
fn the_page_in_chromium_lists_the_missions_and_shows_a_verification() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have Debian's chromium (.ci/run installs it)"
        );
        eprintln!("no /usr/bin/chromium here: apt-get install chromium to run this test");
        return;
    };
    let (rt, addr) = serve(None, None);
    let base = format!("http://{addr}/");
    let dom = dump(&browser, &base, 5000, "start");
    assert!(
        dom.contains("rauvi 0.1.0"),
        "the status from the API: {dom}"
    );
    assert!(
        dom.contains(r#"<option value="missions/object_recovery.mcl">"#),
        "the missions from the API: {dom}"
    );
    let dom = dump(
        &browser,
        &format!("{base}?mission=missions/object_recovery.mcl&verify=1"),
        8000,
        "verified",
    );
    assert!(
        dom.contains("proved deadlock-free and properly terminating"),
        "{dom}"
    );
    assert!(dom.contains("places,"), "the net's size: {dom}");
    // The certificate and the loop report, as the API gives them for the same mission.
    let api = hmi::router(hmi::Config {
        root: root(),
        mosaic: None,
        token: None,
        logs: None,
        attach: None,
    });
    let read = |p: &str| std::fs::read_to_string(root().join(p)).expect("a shipped file");
    let request = serde_json::json!({
        "source": read("missions/object_recovery.mcl"),
        "params": read("missions/object_recovery.params.toml"),
    });
    let (_, v) = rt.block_on(common::post_text(&api, "/api/verify", &request.to_string()));
    let c = &v["certificate"];
    let how = format!(
        "by construction: {} tasks composed by {} structures",
        c["tasks"], c["structures"]
    );
    assert!(dom.contains(&how), "{how}: {dom}");
    let loops = v["loops"].as_array().expect("the loop report");
    assert!(!loops.is_empty());
    for l in loops {
        let at = format!("loop at {}:{}", l["line"], l["column"]);
        assert!(dom.contains(&at), "{at}: {dom}");
    }
    // A mission that is not shipped: the page says so.
    let dom = dump(
        &browser,
        &format!("{base}?mission=missions/../Cargo.toml&verify=1"),
        5000,
        "refused",
    );
    assert!(dom.contains("no shipped mission"), "{dom}");
}

mod common;

/// Debian's chromedriver, started on a free loopback port; killed when dropped.
struct Driver {
    child: std::process::Child,
    port: u16,
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The installed chromedriver (`None`: the test says so; in CI it fails).
///
/// The port is one the kernel had free a moment before, so a test running beside this one
/// may take it first (its server, or its own chromedriver): this chromedriver then exits at
/// once while the port answers for the other. A driver that is not running once its port
/// answers is started again on another port.
fn chromedriver() -> Option<Driver> {
    let path = PathBuf::from("/usr/bin/chromedriver");
    if !path.is_file() {
        return None;
    }
    for _ in 0..5 {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port();
        let child = Command::new(&path)
            .arg(format!("--port={port}"))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        let mut driver = Driver { child, port };
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
        let mut exited = false;
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                std::time::Instant::now() < deadline,
                "chromedriver does not listen on {port}"
            );
            if matches!(driver.child.try_wait(), Ok(Some(_))) {
                exited = true;
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        // A driver that could not bind its port exits within milliseconds.
        std::thread::sleep(std::time::Duration::from_millis(300));
        if !exited && matches!(driver.child.try_wait(), Ok(None)) {
            return Some(driver);
        }
        eprintln!("chromedriver on port {port} exited (the port was taken): another port");
    }
    panic!("chromedriver exits on five ports in a row")
}

/// Debian's chromium and a chromedriver for it, and a fresh directory for the test's files
/// (`None` outside CI when they are not installed: the test says so and passes; in CI it
/// fails).
fn webdriver(name: &str) -> Option<(PathBuf, Driver, PathBuf)> {
    let (Some(browser), Some(driver)) = (chromium(), chromedriver()) else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have Debian's chromium and chromium-driver (.ci/run installs them)"
        );
        eprintln!(
            "no /usr/bin/chromium or /usr/bin/chromedriver: apt-get install chromium chromium-driver"
        );
        return None;
    };
    let base = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    Some((browser, driver, base))
}

/// A WebDriver session on Debian's chromium, headless, talking only to loopback.
async fn session(
    driver: &Driver,
    browser: &std::path::Path,
    profile: &std::path::Path,
) -> fantoccini::Client {
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        serde_json::json!({
            "binary": browser,
            "args": [
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--no-first-run", "--window-size=1400,2400",
                format!("--user-data-dir={}", profile.display()),
            ],
        }),
    );
    let connector = hyper_util::client::legacy::connect::HttpConnector::new();
    fantoccini::ClientBuilder::new(connector)
        .capabilities(caps)
        .connect(&format!("http://127.0.0.1:{}", driver.port))
        .await
        .expect("a WebDriver session")
}

/// Clicks the canvas at mosaic pixel `p`, the page at 1:1 (pixel (x, y) is the canvas'
/// point (x, y)). The canvas may sit at a fractional position: the click goes to the whole
/// viewport point whose distance from the canvas' corner rounds (as the page rounds) to `p`.
async fn click_pixel(c: &fantoccini::Client, p: [i64; 2]) {
    click_canvas(c, "mosaic", p).await;
}

/// Clicks the canvas `id` in the pixel `p` of its own coordinates (the canvas drawn 1:1);
/// the canvas coordinates the page's event sees (client position − the canvas' corner).
async fn click_canvas(c: &fantoccini::Client, id: &str, p: [i64; 2]) -> [f64; 2] {
    use fantoccini::actions::{InputSource, MOUSE_BUTTON_LEFT, MouseActions, PointerAction};
    let corner = c
        .execute(
            &format!("const r = document.getElementById('{id}').getBoundingClientRect(); return [r.left, r.top]"),
            vec![],
        )
        .await
        .expect("the canvas' place");
    let edge = |k: usize| corner[k].as_f64().expect("a number");
    let at = |k: usize| (edge(k) + p[k] as f64 - 0.5).ceil();
    let actions = MouseActions::new("mouse".to_owned())
        .then(PointerAction::MoveTo {
            duration: None,
            x: at(0),
            y: at(1),
        })
        .then(PointerAction::Down {
            button: MOUSE_BUTTON_LEFT,
        })
        .then(PointerAction::Up {
            button: MOUSE_BUTTON_LEFT,
        });
    c.perform_actions(actions).await.expect("a click");
    [at(0) - edge(0), at(1) - edge(1)]
}

/// The text of the page's element `id`, as the DOM has it (`textContent`: newlines kept).
async fn text_of(c: &fantoccini::Client, id: &str) -> String {
    let v = c
        .execute(
            &format!("return document.getElementById('{id}').textContent"),
            vec![],
        )
        .await
        .expect("the page answers");
    v.as_str().map(str::to_owned).unwrap_or_default()
}

#[test]
fn clicking_known_mosaic_pixels_writes_the_expected_xml_and_a_proved_mission() {
    let Some((browser, driver, base)) = webdriver("rauvi-hmi-click") else {
        return;
    };
    let mosaic = base.join("mosaic");
    common::synthetic_mosaic(&mosaic);
    let (rt, addr) = serve(Some(mosaic.clone()), None);
    let shots = root().join("target/hmi-screenshots");
    std::fs::create_dir_all(&shots).expect("screenshot dir");
    rt.block_on(async {
        let c = session(&driver, &browser, &base.join("profile")).await;
        let wait = std::time::Duration::from_secs(30);
        c.goto(&format!("http://{addr}/?zoom=1&task=object_recovery"))
            .await
            .expect("the page");
        c.wait()
            .at_most(wait)
            .for_element(fantoccini::Locator::Css("canvas[data-ready='1']"))
            .await
            .expect("the mosaic shows");
        c.execute("document.getElementById('mosaic').scrollIntoView()", vec![])
            .await
            .expect("scrolled");
        let clicks = common::clicks();
        for key in ["target", "grasp"] {
            for p in clicks[key].as_array().expect("points") {
                let p = [p[0].as_i64().expect("x"), p[1].as_i64().expect("y")];
                click_pixel(&c, p).await;
            }
        }
        let readouts = text_of(&c, "readouts").await;
        assert!(
            readouts.contains("(281, 174) px"),
            "the page shows the clicked grasp point: {readouts}"
        );
        click_id(&c, "characterise").await;
        c.wait()
            .at_most(wait)
            .for_element(fantoccini::Locator::Css("#target-verdict.proved"))
            .await
            .expect("the instantiated mission is proved");
        let xml = text_of(&c, "xml").await;
        let png = c.screenshot().await.expect("a screenshot");
        std::fs::write(shots.join("target.png"), png).expect("save");
        assert_eq!(xml, common::golden(&mosaic));
        let verdict = text_of(&c, "target-verdict").await;
        assert!(verdict.contains("proved deadlock-free"), "{verdict}");
        // The same XML brought as a file: instantiated again, proved.
        let file = base.join("brought.xml");
        std::fs::write(&file, common::golden(&mosaic)).expect("write");
        c.find(fantoccini::Locator::Id("xml-import"))
            .await
            .expect("the file input")
            .send_keys(&file.display().to_string())
            .await
            .expect("chosen");
        until(
            &c,
            "the brought XML",
            "document.getElementById('target-verdict').textContent.startsWith('brought.xml (Object recovery): mission proved')",
            30,
        )
        .await;
        c.close().await.expect("close");
    });
    drop(driver);
    let _ = std::fs::remove_dir_all(&base);
}

/// Clicks the page's element `id`.
async fn click_id(c: &fantoccini::Client, id: &str) {
    c.find(fantoccini::Locator::Id(id))
        .await
        .expect("the element")
        .click()
        .await
        .expect("clicked");
}

/// Waits until the page's `script` (an expression) is true.
async fn until(c: &fantoccini::Client, what: &str, script: &str, secs: u64) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(secs);
    loop {
        let v = c
            .execute(&format!("return Boolean({script})"), vec![])
            .await
            .expect("the page answers");
        if v == serde_json::Value::Bool(true) {
            return;
        }
        let status = text_of(c, "run-status").await;
        assert!(
            std::time::Instant::now() < deadline,
            "waited {secs} s for {what}; the run says: {status}"
        );
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
}

#[test]
fn a_mosaic_uploaded_from_the_page_is_shown_and_a_bad_one_is_refused() {
    let Some((browser, driver, base)) = webdriver("rauvi-hmi-upload") else {
        return;
    };
    let made = base.join("made-elsewhere");
    common::synthetic_mosaic(&made);
    std::fs::write(base.join("not.png"), b"\xFF\xD8\xFF\xE0 a JPEG's start").expect("write");
    let (rt, addr) = serve(None, Some(base.join("logs")));
    rt.block_on(async {
        let c = session(&driver, &browser, &base.join("profile")).await;
        c.goto(&format!("http://{addr}/")).await.expect("the page");
        until(
            &c,
            "no mosaic said",
            "document.getElementById('mosaic-status').textContent.length > 0",
            30,
        )
        .await;
        let choose = |id: &'static str, file: PathBuf| {
            let c = c.clone();
            async move {
                c.find(fantoccini::Locator::Id(id))
                    .await
                    .expect("the file input")
                    .send_keys(&file.display().to_string())
                    .await
                    .expect("chosen");
            }
        };
        // Not a PNG: refused, said in the page, nothing shown.
        choose("mosaic-png", base.join("not.png")).await;
        choose("mosaic-georef", made.join("georef.toml")).await;
        click_id(&c, "mosaic-upload").await;
        until(
            &c,
            "the refusal",
            "document.getElementById('mosaic-status').textContent.startsWith('the upload: ')",
            30,
        )
        .await;
        let said = text_of(&c, "mosaic-status").await;
        assert!(said.contains("PNG"), "{said}");
        let ready = c
            .execute(
                "return document.getElementById('mosaic').dataset.ready || ''",
                vec![],
            )
            .await
            .expect("the canvas");
        assert_eq!(ready, serde_json::json!(""), "nothing shown");
        // The real one: kept, shown, its size and scale said.
        choose("mosaic-png", made.join("mosaic.png")).await;
        click_id(&c, "mosaic-upload").await;
        until(
            &c,
            "the uploaded mosaic",
            "document.getElementById('mosaic').dataset.ready === '1'",
            30,
        )
        .await;
        let said = text_of(&c, "mosaic-status").await;
        assert!(said.starts_with("mosaic 600 × 400 px"), "{said}");
        c.close().await.expect("close");
    });
    drop(driver);
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_run_started_from_the_page_is_watched_live_paused_resumed_and_aborted() {
    let Some((browser, driver, base)) = webdriver("rauvi-hmi-live") else {
        return;
    };
    // A mosaic on the server: the live track is drawn over it.
    let mosaic = base.join("mosaic");
    common::synthetic_mosaic(&mosaic);
    let (rt, addr) = serve(Some(mosaic), None);
    let shots = root().join("target/hmi-screenshots");
    std::fs::create_dir_all(&shots).expect("screenshot dir");
    rt.block_on(async {
        let c = session(&driver, &browser, &base.join("profile")).await;
        c.goto(&format!("http://{addr}/")).await.expect("the page");
        until(&c, "the scenarios", "document.querySelectorAll('#scenarios option').length > 1", 30).await;
        // A short mission in the editor, at 10 × real time.
        c.execute(
            "document.getElementById('source').value = arguments[0]; document.getElementById('params').value = ''; document.getElementById('speed').value = '10';",
            vec![serde_json::json!(
                "mission { try { Vehicle(ON); AchieveAltitude(2); Goto(4, 0); Surface(); Vehicle(OFF) } \
                 catch { parallel { LowBattery(5) } or { WaterLeakage() } } do { AbortMission() } }"
            )],
        )
        .await
        .expect("the editor");
        // The net, marked live, open before the run starts.
        c.execute("document.getElementById('live-net').open = true", vec![])
            .await
            .expect("opened");
        click_id(&c, "run").await;
        let canvas = "document.getElementById('track').dataset";
        until(&c, "the track to move", &format!("Number({canvas}.moved) > 0.5"), 120).await;
        until(&c, "the mosaic under the track", &format!("{canvas}.mosaic === '1'"), 30).await;
        click_id(&c, "pause").await;
        until(&c, "the pause", "document.getElementById('run-status').dataset.state === 'paused'", 60).await;
        until(&c, "the pause in the events", "document.getElementById('events').textContent.includes('operator hmi: Pause')", 30).await;
        // The net is drawn (every place of it) with its marking.
        until(&c, "the net drawn and marked", "Number(document.getElementById('live-net-svg').dataset.marked) > 0", 60).await;
        let places = c
            .execute("return document.getElementById('live-net-svg').dataset.places", vec![])
            .await
            .expect("places");
        assert_ne!(places, serde_json::json!("0"), "the net's places");
        // The safety monitors: both watching, the battery beside LowBattery's level.
        until(&c, "two monitors watching", "document.getElementById('monitors').dataset.watching === '2'", 30).await;
        let monitors = text_of(&c, "monitors").await;
        assert!(monitors.contains("true below 5 %") && monitors.contains("no leak"), "{monitors}");
        let live = c.find(fantoccini::Locator::Id("live")).await.expect("the run");
        let png = live.screenshot().await.expect("a screenshot");
        std::fs::write(shots.join("run-paused.png"), png).expect("save");
        click_id(&c, "resume").await;
        until(&c, "the end", "document.getElementById('run-status').dataset.state === 'ended'", 180).await;
        let status = text_of(&c, "run-status").await;
        assert!(status.starts_with("mission ok"), "{status}");
        let events = text_of(&c, "events").await;
        let at = |l: &str| events.find(l).unwrap_or(usize::MAX);
        assert!(at("operator hmi: Resume") < at("start Surface()"), "{events}");
        let figures = c
            .execute(&format!("return [{canvas}.points, {canvas}.lag, {canvas}.rate]"), vec![])
            .await
            .expect("figures");
        eprintln!("live view: [track points, last lag ms, samples in the last second] = {figures}");
        let png = live.screenshot().await.expect("a screenshot");
        std::fs::write(shots.join("run-ended.png"), png).expect("save");
        // Again, aborted this time.
        click_id(&c, "run").await;
        until(&c, "the second run", "document.getElementById('run-status').dataset.state === 'running'", 60).await;
        until(&c, "the track to move", &format!("Number({canvas}.moved) > 0.2"), 120).await;
        click_id(&c, "abort").await;
        until(&c, "the abort", "document.getElementById('run-status').dataset.state === 'ended'", 120).await;
        let status = text_of(&c, "run-status").await;
        assert!(status.starts_with("mission aborted"), "{status}");
        c.close().await.expect("close");
    });
    drop(driver);
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_replay_scrubs_to_a_given_time() {
    let Some((browser, driver, base)) = webdriver("rauvi-hmi-replay-page") else {
        return;
    };
    let logs = base.join("logs");
    let (rt, addr) = serve(None, Some(logs.clone()));
    // A run's log, made through the API (camera on), and its timeline as the API gives it.
    let api = hmi::router(hmi::Config {
        root: root(),
        mosaic: None,
        token: None,
        logs: Some(logs.clone()),
        attach: None,
    });
    let (name, timeline) = rt.block_on(async {
        let run = serde_json::json!({
            "source": common::GUARDED,
            "speed": 1000,
            "scenario": "missions/scenarios/water_leak.toml",
        });
        let (s, r) = common::post_text(&api, "/api/run", &run.to_string()).await;
        assert_eq!(s.as_u16(), 202, "{r}");
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(300);
        let status = loop {
            let s = common::get_json(&api, "/api/run").await;
            if s["state"] == "ended" {
                break s;
            }
            assert!(std::time::Instant::now() < deadline, "{s}");
            tokio::time::sleep(std::time::Duration::from_millis(100)).await;
        };
        let log = PathBuf::from(status["log"].as_str().expect("log"));
        let name = log
            .file_name()
            .expect("name")
            .to_string_lossy()
            .into_owned();
        let tl = common::get_json(&api, &format!("/api/replay?log={name}")).await;
        (name, tl)
    });
    // A few seconds after the first image.
    let first_image = timeline["images"][0].as_f64().expect("the run has images");
    let at = ((first_image + 3.0) * 10.0).round() / 10.0;
    let lines_then = timeline["lines"]
        .as_array()
        .expect("lines")
        .iter()
        .filter(|l| l["t"].as_f64().is_some_and(|t| t <= at))
        .count();
    let shots = root().join("target/hmi-screenshots");
    std::fs::create_dir_all(&shots).expect("screenshot dir");
    rt.block_on(async {
        let c = session(&driver, &browser, &base.join("profile")).await;
        c.goto(&format!("http://{addr}/?replay={name}&t=5"))
            .await
            .expect("the page");
        until(&c, "the log to open", "document.getElementById('replay-status').dataset.open", 60).await;
        assert_eq!(text_of(&c, "replay-time").await.split(' ').next(), Some("5.0"));
        // The operator drags the slider there.
        c.execute(
            "const s = document.getElementById('scrub'); s.value = arguments[0]; s.dispatchEvent(new Event('input'));",
            vec![serde_json::json!(at)],
        )
        .await
        .expect("scrubbed");
        until(
            &c,
            "the scrub",
            &format!("document.getElementById('scrub').dataset.shown === '{at:.1}'"),
            30,
        )
        .await;
        let count = c
            .execute("return document.getElementById('replay-events').dataset.count", vec![])
            .await
            .expect("count");
        assert_eq!(count, serde_json::json!(lines_then.to_string()), "the events up to {at} s");
        // The camera is on by then: its last image is shown.
        until(&c, "the image", "document.getElementById('replay-image').naturalWidth > 0", 30).await;
        // Both safety monitors watching then; the net drawn from the log, marked then.
        let monitors = "document.getElementById('replay-monitors').dataset";
        until(&c, "two monitors watching", &format!("{monitors}.watching === '2' && {monitors}.tripped === '0'"), 30).await;
        c.execute("document.getElementById('replay-net').open = true", vec![])
            .await
            .expect("opened");
        let net = "document.getElementById('replay-net-svg').dataset";
        until(&c, "the replayed net drawn and marked", &format!("Number({net}.marked) > 0"), 60).await;
        let marked_then = c
            .execute(&format!("return {net}.marked"), vec![])
            .await
            .expect("marked");
        c.execute("document.getElementById('replay').scrollIntoView()", vec![])
            .await
            .expect("scrolled");
        let section = c.find(fantoccini::Locator::Id("replay")).await.expect("the replay");
        let png = section.screenshot().await.expect("a screenshot");
        std::fs::write(shots.join("replay.png"), png).expect("save");
        // After the leak (120 s): WaterLeakage() is true, and the net's marking moved on.
        c.execute(
            "const s = document.getElementById('scrub'); s.value = '125'; s.dispatchEvent(new Event('input'));",
            vec![],
        )
        .await
        .expect("scrubbed");
        until(&c, "the leak seen by its monitor", &format!("{monitors}.tripped === '1'"), 30).await;
        let leak = text_of(&c, "replay-monitors").await;
        assert!(leak.contains("leak injected at 120.0 s"), "{leak}");
        let marked_after = c
            .execute(&format!("return {net}.marked"), vec![])
            .await
            .expect("marked");
        eprintln!("replayed net: marked places at {at} s {marked_then}, at 125 s {marked_after}");
        let png = section.screenshot().await.expect("a screenshot");
        std::fs::write(shots.join("replay-after-leak.png"), png).expect("save");
        c.close().await.expect("close");
    });
    drop(driver);
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_survey_planned_on_the_base_map_is_proved_and_starts_from_the_page() {
    let Some((browser, driver, base)) = webdriver("rauvi-hmi-survey-page") else {
        return;
    };
    let (rt, addr) = serve(None, Some(base.join("logs")));
    let shots = root().join("target/hmi-screenshots");
    std::fs::create_dir_all(&shots).expect("screenshot dir");
    let api = hmi::router(hmi::Config {
        root: root(),
        mosaic: None,
        token: None,
        logs: None,
        attach: None,
    });
    rt.block_on(async {
        let c = session(&driver, &browser, &base.join("profile")).await;
        // Two clicks on the base map, then Plan: the area the page asks for is where the
        // clicks fell on the map's metric grid (the scenario's extent fitted to the 800 × 500
        // canvas, north up, one scale; whole decimetres), computed here from the API's map.
        let map = common::get_json(&api, "/api/scenario").await;
        let extent = |k: &str, i: usize| map[k][i].as_f64().expect("the map's extent");
        let (n0, n1, e0, e1) = (
            extent("north", 0),
            extent("north", 1),
            extent("east", 0),
            extent("east", 1),
        );
        let k = (800.0 / (e1 - e0)).min(500.0 / (n1 - n0));
        let (ox, oy) = ((800.0 - (e1 - e0) * k) / 2.0, (500.0 - (n1 - n0) * k) / 2.0);
        let world = |[px, py]: [f64; 2]| {
            let dm = |v: f64| (v * 10.0).round() / 10.0;
            [dm((500.0 - py - oy) / k + n0), dm((px - ox) / k + e0)]
        };
        c.goto(&format!("http://{addr}/")).await.expect("the page");
        until(
            &c,
            "the base map",
            "document.getElementById('basemap').dataset.ready === '1'",
            30,
        )
        .await;
        c.execute(
            "document.getElementById('basemap').scrollIntoView()",
            vec![],
        )
        .await
        .expect("scrolled");
        let a = world(click_canvas(&c, "basemap", [330, 180]).await);
        let b = world(click_canvas(&c, "basemap", [450, 300]).await);
        click_id(&c, "survey-plan").await;
        until(
            &c,
            "the clicked plan",
            "document.querySelector('#survey-verdict.proved')",
            60,
        )
        .await;
        let facts = text_of(&c, "survey-facts").await;
        let area = format!(
            "{}…{} N, {}…{} E",
            a[0].min(b[0]),
            a[0].max(b[0]),
            a[1].min(b[1]),
            a[1].max(b[1])
        );
        assert!(facts.contains(&area), "clicked {area}: {facts}");
        // The proof and the warnings beside the plan.
        let proof = text_of(&c, "survey-proof").await;
        assert!(proof.contains("by construction:"), "{proof}");
        c.goto(&format!("http://{addr}/?survey=8,-7,16,-1"))
            .await
            .expect("the page");
        until(
            &c,
            "the plan",
            "document.querySelector('#survey-verdict.proved')",
            60,
        )
        .await;
        let facts = text_of(&c, "survey-facts").await;
        assert!(facts.contains("8…16 N, -7…-1 E: 48 m²"), "{facts}");
        let xml = text_of(&c, "survey-xml").await;
        assert!(xml.contains("<NorthMin>8</NorthMin>"), "{xml}");
        let section = c
            .find(fantoccini::Locator::Id("survey"))
            .await
            .expect("the survey");
        let png = section.screenshot().await.expect("a screenshot");
        std::fs::write(shots.join("survey.png"), png).expect("save");
        // Run it: the instantiated survey goes to the editor and runs; then it is aborted.
        click_id(&c, "survey-run").await;
        until(
            &c,
            "the survey's run",
            "document.getElementById('run-status').dataset.state === 'running'",
            60,
        )
        .await;
        let source = c
            .execute("return document.getElementById('source').value", vec![])
            .await
            .expect("the editor");
        assert!(
            source
                .as_str()
                .is_some_and(|s| s.contains("Survey(8, -7, 16, -1, 2.5, 0.5)")),
            "{source}"
        );
        click_id(&c, "abort").await;
        until(
            &c,
            "the abort",
            "document.getElementById('run-status').dataset.state === 'ended'",
            120,
        )
        .await;
        c.close().await.expect("close");
    });
    drop(driver);
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn figures_a_4096_pixel_mosaic_shows_and_the_time_is_reported() {
    let Some((browser, driver, base)) = webdriver("rauvi-hmi-big-mosaic") else {
        return;
    };
    // 4096 × 4096 px of sand ripples (a realistic PNG size: it compresses as a seabed does).
    let dir = base.join("mosaic");
    std::fs::create_dir_all(&dir).expect("dir");
    let img = image::GrayImage::from_fn(4096, 4096, |x, y| {
        let (x, y) = (f64::from(x), f64::from(y));
        let v = 120.0 + 40.0 * ((x * 0.7 + y * 0.3) / 9.0).sin() + 10.0 * (y / 31.0).cos();
        image::Luma([v.clamp(0.0, 255.0) as u8 ^ ((x as u32 * 31 + y as u32 * 17) % 7) as u8])
    });
    img.save(dir.join("mosaic.png")).expect("png");
    std::fs::write(
        dir.join("georef.toml"),
        "origin_north = 20.0\norigin_east = -10.0\nmetres_per_pixel = 0.004\n",
    )
    .expect("georef");
    let bytes = std::fs::metadata(dir.join("mosaic.png"))
        .expect("png")
        .len();
    let (rt, addr) = serve(Some(dir), None);
    rt.block_on(async {
        let c = session(&driver, &browser, &base.join("profile")).await;
        let t0 = std::time::Instant::now();
        c.goto(&format!("http://{addr}/")).await.expect("the page");
        until(&c, "the mosaic", "document.getElementById('mosaic').dataset.ready === '1'", 120).await;
        let wall = t0.elapsed();
        let shown = c
            .execute("return document.getElementById('mosaic').dataset.shownMs", vec![])
            .await
            .expect("the figure");
        let status = text_of(&c, "mosaic-status").await;
        assert!(status.contains("4096 × 4096"), "{status}");
        eprintln!(
            "figure: a 4096 × 4096 mosaic ({:.1} MB PNG) shows {shown} ms after the page starts ({} ms from the request, as the test saw it)",
            bytes as f64 / 1e6,
            wall.as_millis()
        );
        c.close().await.expect("close");
    });
    drop(driver);
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn an_attached_page_shows_the_mission_run_elsewhere_and_offers_no_command_read_only() {
    let Some((browser, driver, base)) = webdriver("rauvi-hmi-attached") else {
        return;
    };
    // The executive's side of the view, on real iceoryx2 services; the HMI attached read-only.
    let domain = blackboard::Domain::isolated("hmibrat");
    let view = aal::ViewSender::open(domain.node("mcs").expect("node")).expect("view");
    let (rt, addr) = serve_config(hmi::Config {
        root: root(),
        mosaic: None,
        token: None,
        logs: None,
        attach: Some(hmi::Attach {
            domain: domain.clone(),
            commands: false,
        }),
    });
    let asked = (0..250).any(|_| {
        std::thread::sleep(std::time::Duration::from_millis(20));
        view.asked().expect("asks")
    });
    assert!(asked, "the attached HMI asks for the story");
    let send = |seq: u64, event: &str, data: serde_json::Value| {
        let m = runner::view::ViewMessage {
            from: 3,
            seq,
            event: event.into(),
            data,
        };
        view.send(&serde_json::to_vec(&m).expect("JSON"))
            .expect("sent");
    };
    send(
        1,
        "start",
        serde_json::json!({ "mission": "far_away.mcl", "dot": "", "start": [0.0, 0.0, 0.0], "recovery": [0.0, 0.0, 0.0], "object": null, "limit": 60.0 }),
    );
    send(
        2,
        "sample",
        serde_json::json!({ "t": 12.5, "truth": [1.0, 2.0, 3.0, 0.0], "nav": [1.1, 2.0, 3.0, 0.0], "battery": 0.75, "lights": true, "active": ["StationKeeping()"], "object": null }),
    );
    let prefix = domain.prefix().to_owned();
    rt.block_on(async {
        let c = session(&driver, &browser, &base.join("profile")).await;
        c.goto(&format!("http://{addr}/")).await.expect("the page");
        until(
            &c,
            "the attached mission's sample",
            "document.getElementById('run-facts').textContent.includes('StationKeeping()')",
            30,
        )
        .await;
        let facts = text_of(&c, "run-facts").await;
        assert!(
            facts.contains(&format!("the mission of domain {prefix} · read-only")),
            "{facts}"
        );
        assert!(facts.contains("far_away.mcl"), "{facts}");
        for button in ["run", "pause", "resume", "abort"] {
            let disabled = c
                .execute(
                    &format!("return document.getElementById('{button}').disabled"),
                    vec![],
                )
                .await
                .expect("the page answers");
            assert_eq!(disabled, serde_json::Value::Bool(true), "{button}");
        }
        let shots = root().join("target/hmi-screenshots");
        std::fs::create_dir_all(&shots).expect("screenshot dir");
        let png = c.screenshot().await.expect("a screenshot");
        std::fs::write(shots.join("attached.png"), png).expect("saved");
        let _ = c.close().await;
    });
    let _ = std::fs::remove_dir_all(&base);
}
