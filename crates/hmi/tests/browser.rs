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
    let rt = tokio::runtime::Runtime::new().expect("runtime");
    let listener = rt
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .expect("bind");
    let addr = listener.local_addr().expect("addr");
    let config = hmi::Config {
        root: root(),
        mosaic: None,
        token: None,
    };
    rt.spawn(async move {
        axum::serve(listener, hmi::router(config))
            .await
            .expect("serve");
    });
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
    // A mission that is not shipped: the page says so.
    let dom = dump(
        &browser,
        &format!("{base}?mission=missions/../Cargo.toml&verify=1"),
        5000,
        "refused",
    );
    assert!(dom.contains("no shipped mission"), "{dom}");
}
