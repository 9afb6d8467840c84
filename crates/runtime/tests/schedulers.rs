//! The schedulers' mechanisms, with injected clocks: release order in lockstep, absolute
//! deadlines without drift, overrun accounting. No test here depends on how fast the
//! machine is.

use std::sync::{Arc, Mutex};

use proptest::prelude::*;
use runtime::{
    Clock, Error, FnTask, Lockstep, MILLISECOND, Monotonic, Periodic, RealTime, RealTimeOptions,
    Release, Simulated, Step,
};

type Log = Arc<Mutex<Vec<(u64, String, u64)>>>;

fn logging(name: &str, period: u64, offset: u64, log: &Log) -> impl Periodic + 'static {
    let log = Arc::clone(log);
    let owned = name.to_owned();
    FnTask::new(name, period, move |r: &Release| {
        log.lock().expect("log").push((r.at, owned.clone(), r.tick));
        Step::Continue
    })
    .with_offset(offset)
}

#[test]
fn lockstep_releases_in_rate_monotonic_then_insertion_order() {
    let run = || {
        let log: Log = Arc::default();
        let mut s = Lockstep::new(0);
        s.add(logging("a10", 10 * MILLISECOND, 0, &log))
            .expect("add");
        s.add(logging("b5", 5 * MILLISECOND, 0, &log)).expect("add");
        s.add(logging("c10", 10 * MILLISECOND, 5 * MILLISECOND, &log))
            .expect("add");
        s.add(logging("d5", 5 * MILLISECOND, 0, &log)).expect("add");
        assert_eq!(s.run_until(20 * MILLISECOND), 20 * MILLISECOND);
        let report = s.finish();
        assert_eq!(report.instants, 5);
        assert_eq!(report.tasks[1].steps, 5);
        log.lock().expect("log").clone()
    };
    let log = run();
    let names: Vec<(u64, &str)> = log
        .iter()
        .map(|(t, n, _)| (t / MILLISECOND, n.as_str()))
        .collect();
    assert_eq!(
        names,
        vec![
            (0, "b5"),
            (0, "d5"),
            (0, "a10"),
            (5, "b5"),
            (5, "d5"),
            (5, "c10"),
            (10, "b5"),
            (10, "d5"),
            (10, "a10"),
            (15, "b5"),
            (15, "d5"),
            (15, "c10"),
            (20, "b5"),
            (20, "d5"),
            (20, "a10"),
        ]
    );
    assert_eq!(run(), log, "the same tasks give the same releases");
}

#[test]
fn lockstep_stops_releasing_finished_tasks_and_refuses_period_zero() {
    let mut s = Lockstep::new(1000);
    let mut n = 0;
    s.add(FnTask::new("three", 10, move |_| {
        n += 1;
        if n == 3 { Step::Finish } else { Step::Continue }
    }))
    .expect("add");
    assert_eq!(s.next_release(), Some(1000));
    while s.step().is_some() {}
    assert_eq!(s.now(), 1020);
    assert_eq!(s.next_release(), None);
    assert_eq!(s.finish().tasks[0].steps, 3);

    let mut s = Lockstep::new(0);
    let err = s
        .add(FnTask::new("never", 0, |_| Step::Continue))
        .expect_err("period 0");
    assert_eq!(err, Error::ZeroPeriod("never".into()));
    assert!(err.to_string().contains("period 0"));
}

#[test]
fn lockstep_run_while_stops_when_told() {
    let mut s = Lockstep::new(0);
    s.add(FnTask::new("t", 7, |_| Step::Continue)).expect("add");
    let end = s.run_while(1_000, |now| now < 30);
    assert_eq!(end, 35);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    /// Every task is released exactly at offset + k·period for every k up to the end, the
    /// instants never go back, and within an instant the order is (period, insertion).
    #[test]
    fn lockstep_releases_every_task_at_its_own_times(
        tasks in proptest::collection::vec((1u64..50, 0u64..50), 1..6),
        end in 0u64..500,
    ) {
        let log: Log = Arc::default();
        let mut s = Lockstep::new(0);
        for (i, (period, offset)) in tasks.iter().enumerate() {
            s.add(logging(&format!("{i}"), *period, *offset, &log)).expect("add");
        }
        s.run_until(end);
        let log = log.lock().expect("log").clone();
        for w in log.windows(2) {
            prop_assert!(w[0].0 <= w[1].0);
            if w[0].0 == w[1].0 {
                let (a, b): (usize, usize) = (w[0].1.parse().expect("i"), w[1].1.parse().expect("i"));
                prop_assert!((tasks[a].0, a) < (tasks[b].0, b));
            }
        }
        for (i, (period, offset)) in tasks.iter().enumerate() {
            let mine: Vec<u64> = log.iter().filter(|e| e.1 == i.to_string()).map(|e| e.0).collect();
            let expected: Vec<u64> = (0..).map(|k| offset + k * period).take_while(|&t| t <= end).collect();
            prop_assert_eq!(mine, expected);
        }
    }
}

/// A deterministic jitter generator (xorshift).
fn jitter(mut seed: u64, max: u64) -> impl FnMut(u64) -> u64 + Send {
    move |_| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed % max
    }
}

#[test]
fn real_time_releases_stay_on_absolute_deadlines_under_jitter() {
    let period = MILLISECOND;
    let clock = Arc::new(Simulated::new(0).with_wake_delay(jitter(42, period / 2)));
    let seen: Arc<Mutex<Vec<(u64, u64, u64)>>> = Arc::default();
    let task = {
        let seen = Arc::clone(&seen);
        let clock = Arc::clone(&clock);
        FnTask::new("ctl", period, move |r: &Release| {
            seen.lock().expect("seen").push((r.tick, r.at, clock.now()));
            // Each step takes a tenth of the period.
            clock.advance(period / 10);
            Step::Continue
        })
    };
    let options = RealTimeOptions {
        fifo: false,
        lock_memory: false,
        lead: 0,
    };
    let rt = RealTime::new(clock.clone(), options);
    let (report, _) = rt
        .run(vec![Box::new(task)], Some(10_000 * period))
        .expect("run");
    let seen = seen.lock().expect("seen");
    assert_eq!(seen.len(), 10_000);
    for (k, &(tick, at, woke)) in seen.iter().enumerate() {
        assert_eq!(tick, k as u64);
        assert_eq!(at, k as u64 * period, "release {k} drifted");
        assert!(woke >= at && woke < at + period / 2);
    }
    let stats = &report.tasks[0];
    assert_eq!((stats.steps, stats.overruns, stats.skipped), (10_000, 0, 0));
    assert!(stats.lateness.max < period / 2 && stats.lateness.max > 0);
    // hdrhistogram keeps 3 significant digits.
    let step = stats.step_time.p50 as f64;
    assert!((step - (period / 10) as f64).abs() < 0.001 * step);
    assert_eq!(report.privileges, runtime::Privileges::default());
}

#[test]
fn real_time_counts_overruns_and_skips_the_releases_they_cover() {
    let period = MILLISECOND;
    let clock = Arc::new(Simulated::new(5));
    let ticks: Arc<Mutex<Vec<u64>>> = Arc::default();
    let task = {
        let ticks = Arc::clone(&ticks);
        let clock = Arc::clone(&clock);
        FnTask::new("slow", period, move |r: &Release| {
            ticks.lock().expect("ticks").push(r.tick);
            // Every 10th step takes 2.5 periods.
            clock.advance(if r.tick.is_multiple_of(10) {
                5 * period / 2
            } else {
                1
            });
            Step::Continue
        })
    };
    let rt = RealTime::new(
        clock,
        RealTimeOptions {
            fifo: false,
            lock_memory: false,
            lead: 0,
        },
    );
    let (report, _) = rt
        .run(vec![Box::new(task)], Some(100 * period))
        .expect("run");
    let stats = &report.tasks[0];
    // Ticks 0, 10, 20, ... overrun and cover two releases each.
    let ticks = ticks.lock().expect("ticks");
    assert_eq!(&ticks[..4], &[0, 3, 4, 5]);
    assert!(ticks.iter().all(|t| t % 10 != 1 && t % 10 != 2));
    assert_eq!(stats.overruns, 10);
    assert_eq!(stats.skipped, 20);
    assert_eq!(
        stats.steps + stats.skipped,
        100,
        "every release is run or skipped"
    );
}

#[test]
fn real_time_on_the_monotonic_clock_accounts_for_every_release() {
    let rt = RealTime::new(Arc::new(Monotonic), RealTimeOptions::default());
    let tasks: Vec<Box<dyn Periodic>> = vec![
        Box::new(FnTask::new("fast", MILLISECOND, |_| Step::Continue)),
        Box::new(FnTask::new("slow", 10 * MILLISECOND, |_| Step::Continue)),
    ];
    let (report, tasks) = rt.run(tasks, Some(200 * MILLISECOND)).expect("run");
    assert_eq!(tasks.len(), 2);
    // However loaded the machine, each release is either run or skipped.
    assert_eq!(report.tasks[0].steps + report.tasks[0].skipped, 200);
    assert_eq!(report.tasks[1].steps + report.tasks[1].skipped, 20);
    assert!(report.duration >= 199 * MILLISECOND);
    // Asked for, so reported either way (granted or with a reason).
    assert!(report.privileges.fifo.is_some());
    assert!(report.privileges.lock_memory.is_some());
    for note in report.privileges.notes() {
        eprintln!("{note}");
    }
}

#[test]
fn real_time_stops_on_request_and_when_tasks_finish() {
    let rt = RealTime::new(Arc::new(Monotonic), RealTimeOptions::default());
    let stop = rt.stop_handle();
    let stopper = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(50));
        stop.stop();
    });
    let mut n = 0;
    let tasks: Vec<Box<dyn Periodic>> = vec![
        Box::new(FnTask::new("forever", MILLISECOND, |_| Step::Continue)),
        Box::new(FnTask::new("five", MILLISECOND, move |_| {
            n += 1;
            if n == 5 { Step::Finish } else { Step::Continue }
        })),
    ];
    let (report, _) = rt.run(tasks, None).expect("run");
    stopper.join().expect("stopper");
    assert!(report.tasks[0].steps > 5);
    assert_eq!(report.tasks[1].steps, 5);

    let rt = RealTime::new(Arc::new(Monotonic), RealTimeOptions::default());
    let refused = rt.run(
        vec![Box::new(FnTask::new("zero", 0, |_| Step::Continue))],
        None,
    );
    assert!(matches!(refused, Err(Error::ZeroPeriod(name)) if name == "zero"));
}
