//! Real-time scheduler lateness (release to step start) at 100 Hz and 1 kHz, 10 s each, on an
//! idle machine and with every core kept busy by spinning threads. A report, not a test.
//!
//! `cargo bench -p rauvi-runtime --bench lateness` (`-- --seconds N` to shorten)

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use runtime::{FnTask, Monotonic, Periodic, RealTime, RealTimeOptions, SECOND, Step};

fn run(hz: u64, seconds: u64, loaded: bool) {
    let stop_load = Arc::new(AtomicBool::new(false));
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let load: Vec<_> = (0..if loaded { cores } else { 0 })
        .map(|_| {
            let stop = Arc::clone(&stop_load);
            std::thread::spawn(move || {
                let mut x: u64 = 1;
                while !stop.load(Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            })
        })
        .collect();
    let rt = RealTime::new(Arc::new(Monotonic), RealTimeOptions::default());
    let period = SECOND / hz;
    let tasks: Vec<Box<dyn Periodic>> = vec![Box::new(FnTask::new("ctl", period, |_| {
        // A small control step's worth of work.
        let mut acc = 0.0f64;
        for i in 0..200 {
            acc += std::hint::black_box(i as f64).sqrt();
        }
        std::hint::black_box(acc);
        Step::Continue
    }))];
    let (report, _) = rt.run(tasks, Some(seconds * SECOND)).expect("run");
    stop_load.store(true, Ordering::Relaxed);
    for t in load {
        t.join().expect("load thread");
    }
    let s = &report.tasks[0];
    let us = |ns: u64| ns as f64 / 1e3;
    println!(
        "{hz:>5} Hz  {:<6}  steps {:>6}  overruns {:>3}  skipped {:>3}  lateness p50 {:>7.1} µs  p99 {:>8.1} µs  max {:>8.1} µs  step p50 {:>5.1} µs",
        if loaded { "loaded" } else { "idle" },
        s.steps,
        s.overruns,
        s.skipped,
        us(s.lateness.p50),
        us(s.lateness.p99),
        us(s.lateness.max),
        us(s.step_time.p50),
    );
    for note in report.privileges.notes() {
        println!("       note: {note}");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seconds = args
        .iter()
        .position(|a| a == "--seconds")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing: keep that short.
    let seconds = if args.iter().any(|a| a == "--bench") {
        seconds
    } else {
        1
    };
    println!(
        "real-time scheduler, {seconds} s per line, {} cores",
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    for loaded in [false, true] {
        for hz in [100, 1000] {
            run(hz, seconds, loaded);
        }
    }
}
