//! The exhaustive verifier on the object-recovery mission (issue #18). First the stored
//! states of the full search without edges: the bitset explorer against the compact search
//! (`explore_compact`), markings, time, states/s and bytes per state of each. Then the partial-order
//! reduced search (the default) against the full search (`--no-reduction`), and against
//! spin's `pan` on our Promela export of the same net, compiled with spin's own
//! partial-order reduction on (when spin and gcc are installed), in one run. Printed per
//! input marking: markings explored, wall time and peak heap bytes of each, and the ratios.
//! Criterion then times the reduced verification of the whole mission (both input
//! markings, every property).
//!
//! `cargo bench -p rauvi-mcl --bench verify`. The full search and pan from
//! rest + Begin + Abort (25.8 M markings: about 25 s and 4.5 GB for ours, several minutes
//! and more memory for pan) run only with `RAUVI_BENCH_FULL_ABORT=1`.

use std::path::Path;
use std::process::Command;
use std::sync::atomic::Ordering;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use mcl::{Catalog, compile_source};
use petri::InputMarking;
use petri::explore::{ExploreOptions, explore, explore_compact};
use petri::export::to_promela;
use petri::{Interface, Net, VerifyOptions, verify};

mod counting;
use counting::{PEAK, reset_peak};

/// One verification (both inputs, every property): markings explored from `input`, the
/// time of that input's search, peak heap bytes over the verification.
fn ours(
    net: &Net,
    iface: &Interface,
    reduction: bool,
    input: InputMarking,
) -> (usize, Duration, usize) {
    reset_peak();
    let before = PEAK.load(Ordering::Relaxed);
    let opts = VerifyOptions {
        max_states: 40_000_000,
        reduction,
    };
    let r = verify(net, iface, &opts);
    assert!(r.is_proved(), "{}", r.render_violations());
    let run = r.runs.iter().find(|x| x.input == input).expect("run");
    (
        run.states,
        run.elapsed,
        PEAK.load(Ordering::Relaxed) - before,
    )
}

/// spin's pan with its partial-order reduction (the default build): states stored, the
/// elapsed time pan reports, its memory in MB. `None` without spin or gcc.
fn pan(dir: &Path, net: &Net, iface: &Interface, input: InputMarking) -> Option<(u64, f64, f64)> {
    std::fs::create_dir_all(dir).ok()?;
    std::fs::write(dir.join("model.pml"), to_promela(net, iface, input)).ok()?;
    let ok = |c: &mut Command| {
        c.current_dir(dir)
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
    };
    if !(ok(Command::new("spin").args(["-a", "model.pml"]))
        && ok(Command::new("gcc").args([
            "-O2",
            "-DSAFETY",
            "-DMEMLIM=20000",
            "-o",
            "pan",
            "pan.c",
        ])))
    {
        return None;
    }
    let out = Command::new(dir.join("pan"))
        .arg("-m10000")
        .current_dir(dir)
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let before = |key: &str| -> Option<f64> {
        text.lines()
            .find(|l| l.contains(key))
            .and_then(|l| l.split_whitespace().find_map(|w| w.parse().ok()))
    };
    let states = before("states, stored")? as u64;
    let memory = before("total actual memory usage")?;
    let elapsed = text
        .lines()
        .find(|l| l.contains("elapsed time"))
        .and_then(|l| l.split_whitespace().find_map(|w| w.parse::<f64>().ok()))?;
    Some((states, elapsed, memory))
}

fn bench(c: &mut Criterion) {
    let cat = Catalog::builtin().expect("catalog");
    let params = mcl::params_from_toml(
        include_str!("../../../missions/object_recovery.params.toml"),
        "object_recovery.params.toml",
    )
    .expect("params");
    let src = include_str!("../../../missions/object_recovery.mcl");
    let compiled = compile_source(src, &cat, &params).expect("compiles");
    let (net, iface) = (compiled.net.net(), compiled.net.interface());
    eprintln!(
        "object recovery: {} places, {} transitions",
        net.place_count(),
        net.transition_count()
    );
    // Stored states: the full search without reduction and without edges (reachability,
    // deadlocks, 1-safety), the explorer's bitset states against the compact search's keys,
    // in the same run.
    for input in [InputMarking::Begin, InputMarking::BeginAbort] {
        let init = input.marking(net, &iface);
        let opts = ExploreOptions {
            max_states: 40_000_000,
            record_internal_edges: false,
            internal_only: false,
        };
        let bitset = explore(net, &init, &opts).expect("explores");
        let compact = explore_compact(net, &init, &opts).expect("explores compactly");
        assert_eq!(bitset.len(), compact.len(), "the two searches disagree");
        let rate = |n: usize, t: Duration| n as f64 / t.as_secs_f64() / 1e6;
        eprintln!(
            "{input}: full search, no edges: {} markings; bitset states {:.2} s ({:.1} M states/s), {:.1} B/state; compact ({} bits a key) {:.2} s ({:.1} M states/s), {:.1} B/state; bitset/compact: {:.1}x the bytes, {:.2}x the time",
            compact.len(),
            bitset.elapsed.as_secs_f64(),
            rate(bitset.len(), bitset.elapsed),
            bitset.memory_bytes() as f64 / bitset.len() as f64,
            compact.key_bits(),
            compact.elapsed.as_secs_f64(),
            rate(compact.len(), compact.elapsed),
            compact.memory_bytes() as f64 / compact.len() as f64,
            bitset.memory_bytes() as f64 / compact.memory_bytes() as f64,
            bitset.elapsed.as_secs_f64() / compact.elapsed.as_secs_f64(),
        );
    }
    let full_abort = std::env::var_os("RAUVI_BENCH_FULL_ABORT").is_some();
    let spin_dir = std::env::temp_dir().join(format!("rauvi-bench-verify-{}", std::process::id()));
    for input in [InputMarking::Begin, InputMarking::BeginAbort] {
        let (rs, rt, rm) = ours(net, &iface, true, input);
        eprintln!(
            "{input}: reduced {rs} markings, {:.3} s, peak heap {:.1} MB (verifying both inputs)",
            rt.as_secs_f64(),
            rm as f64 / 1e6
        );
        if input == InputMarking::BeginAbort && !full_abort {
            eprintln!("{input}: full search and pan skipped (RAUVI_BENCH_FULL_ABORT=1 runs them)");
            continue;
        }
        // The full search explores both inputs too; its figure for this input is its run's.
        let (fs, ft, fm) = ours(net, &iface, false, input);
        eprintln!(
            "{input}: full {fs} markings, {:.3} s, peak heap {:.1} MB (verifying both inputs); full/reduced: {:.0}x markings, {:.1}x time, {:.0}x memory",
            ft.as_secs_f64(),
            fm as f64 / 1e6,
            fs as f64 / rs as f64,
            ft.as_secs_f64() / rt.as_secs_f64(),
            fm as f64 / rm as f64
        );
        match pan(&spin_dir.join(format!("{input:?}")), net, &iface, input) {
            Some((ps, pt, pm)) => eprintln!(
                "{input}: spin pan (its partial-order reduction on; one process, so nothing for it to reduce) {ps} states, {pt:.2} s, {pm:.0} MB; pan/reduced: {:.0}x states, {:.1}x time",
                ps as f64 / rs as f64,
                pt / rt.as_secs_f64()
            ),
            None => eprintln!("{input}: spin or gcc missing, pan not run"),
        }
    }
    let _ = std::fs::remove_dir_all(&spin_dir);
    let mut g = c.benchmark_group("verify_object_recovery");
    g.sample_size(10);
    g.bench_function("reduced_both_inputs", |b| {
        b.iter(|| verify(net, &iface, &VerifyOptions::default()).is_proved())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
