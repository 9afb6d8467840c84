//! The navigator on synthetic measurements: a late USBL fix gives the same estimate as the
//! same fix on time; outliers are rejected; dead reckoning ignores fixes; both spellings of
//! the mode. The allocator: directions, saturation, the thrust curve.

use vehicle::{Allocator, Measurement, Mode, Navigator, NavigatorParams, ThrusterModel};

const S: u64 = 1_000_000_000;

/// Moving north at 0.5 m/s (the DVL says 0.45: a scale error), heading 0.
fn stream(until_s: u64) -> Vec<Measurement> {
    let mut out = Vec::new();
    for k in 0..=(until_s * 10) {
        let t = k * S / 10;
        out.push(Measurement::Ahrs {
            stamp: t,
            rpy: [0.0; 3],
            rates: [0.0; 3],
        });
        if k % 2 == 0 {
            out.push(Measurement::Dvl {
                stamp: t,
                velocity: [0.45, 0.0, 0.0],
            });
            out.push(Measurement::Depth {
                stamp: t,
                depth: 10.0,
            });
        }
    }
    out
}

fn fix(at_s: f64) -> Measurement {
    Measurement::Usbl {
        stamp: (at_s * 1e9) as u64,
        position: [0.5 * at_s, 0.0, 10.0],
    }
}

#[test]
fn a_late_fix_gives_the_estimate_of_the_same_fix_on_time() {
    let measurements = stream(30);
    let run = |late: bool| {
        let mut nav = Navigator::new(
            NavigatorParams::default(),
            Mode::Usbl,
            [0.0, 0.0, 10.0],
            0.5,
        );
        let f = fix(20.05);
        let mut delivered = false;
        for m in &measurements {
            let t = m.stamp();
            // On time: at its stamp. Late: 1.3 s after it.
            let due = if late { 21_350_000_000 } else { 20_050_000_000 };
            if !delivered && t >= due {
                nav.measure(f);
                delivered = true;
            }
            nav.measure(*m);
        }
        nav.estimate(30 * S)
    };
    let on_time = run(false);
    let late = run(true);
    // Dead reckoning alone would be at 0.45·30 = 13.5 m; the fix pulls it towards 15 m.
    assert!(on_time.position[0] > 13.9, "{:?}", on_time.position);
    for i in 0..3 {
        assert!(
            (on_time.position[i] - late.position[i]).abs() < 1e-6,
            "{:?} vs {:?}",
            on_time.position,
            late.position
        );
        assert!((on_time.position_sigma[i] - late.position_sigma[i]).abs() < 1e-9);
    }
}

#[test]
fn outliers_are_rejected_and_dead_reckoning_ignores_fixes() {
    let mut nav = Navigator::new(
        NavigatorParams::default(),
        Mode::Usbl,
        [0.0, 0.0, 10.0],
        0.5,
    );
    for m in stream(10) {
        nav.measure(m);
    }
    let before = nav.estimate(10 * S);
    nav.measure(Measurement::Usbl {
        stamp: 10 * S,
        position: [60.0, 40.0, 10.0],
    });
    let after = nav.estimate(10 * S);
    assert_eq!(before.position, after.position);
    assert_eq!(nav.stats().rejected, 1);
    // A fix far in the past (beyond the history) is counted, not applied.
    nav.measure(fix(0.0));
    assert_eq!(nav.stats().too_late, 0, "10 s of history still holds t = 0");

    let mut dr = Navigator::new(
        NavigatorParams::default(),
        Mode::DeadReckoning,
        [0.0, 0.0, 10.0],
        0.5,
    );
    for m in stream(10) {
        dr.measure(m);
    }
    dr.measure(fix(9.0));
    assert_eq!(dr.stats().ignored, 1);
    let e = dr.estimate(10 * S);
    assert!((e.position[0] - 4.5).abs() < 0.05, "{:?}", e.position);
    dr.set_mode(Mode::Usbl);
    assert_eq!(dr.mode(), Mode::Usbl);

    assert_eq!(
        Mode::from_symbol("DEAD_REACKONING"),
        Some(Mode::DeadReckoning)
    );
    assert_eq!(
        Mode::from_symbol("DEAD_RECKONING"),
        Some(Mode::DeadReckoning)
    );
    assert_eq!(Mode::from_symbol("USBL"), Some(Mode::Usbl));
    assert_eq!(Mode::from_symbol("GPS"), None);
}

fn girona_allocator() -> Allocator {
    let t = |position: [f64; 3], direction: [f64; 3]| ThrusterModel {
        position,
        direction,
        max_thrust: 153.8,
    };
    Allocator::new(vec![
        t([-0.3297, -0.2587, -0.021], [1.0, 0.0, 0.0]),
        t([-0.3297, 0.2587, -0.021], [1.0, 0.0, 0.0]),
        t([0.5347, 0.0, -0.3137], [0.0, 0.0, 1.0]),
        t([-0.5827, 0.0, -0.3137], [0.0, 0.0, 1.0]),
        t([-0.0627, 0.0307, -0.021], [0.0, 1.0, 0.0]),
    ])
}

#[test]
fn the_allocator_maps_each_axis_and_scales_when_saturated() {
    let a = girona_allocator();
    let surge = a.thrusts([100.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(
        (surge[0] - 50.0).abs() < 1.0 && (surge[1] - 50.0).abs() < 1.0,
        "{surge:?}"
    );
    let yaw = a.thrusts([0.0, 0.0, 0.0, 0.0, 0.0, 10.0]);
    assert!(
        yaw[0] > 0.0 && yaw[1] < 0.0 && (yaw[0] + yaw[1]).abs() < 1e-6,
        "{yaw:?}"
    );
    let heave = a.thrusts([0.0, 0.0, 100.0, 0.0, 0.0, 0.0]);
    // No pitch moment: the thrusts balance about the centre of gravity.
    assert!(
        (heave[2] * 0.5347 + heave[3] * -0.5827).abs() < 1e-6,
        "{heave:?}"
    );
    assert!((heave[2] + heave[3] - 100.0).abs() < 1.0);
    // Asking four times the surge the pair can give: scaled to the limit, same direction.
    let big = a.thrusts([1200.0, 0.0, 0.0, 0.0, 0.0, 100.0]);
    let limit = big.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!((limit - 153.8).abs() < 1e-6, "{big:?}");
    let small = a.thrusts([120.0, 0.0, 0.0, 0.0, 0.0, 10.0]);
    assert!((big[0] / big[1] - small[0] / small[1]).abs() < 1e-9);
    let cmds = a.commands(&[153.8, -38.45, 0.0, 1000.0, -0.0]);
    assert!((cmds[0] - 1.0).abs() < 1e-12 && (cmds[1] + 0.5).abs() < 1e-12);
    assert_eq!(cmds[3], 1.0, "saturated");
}

#[test]
fn a_navigator_awaiting_its_fix_is_not_valid_until_gps_gives_one() {
    let mut nav = Navigator::awaiting_fix(NavigatorParams::default(), Mode::DeadReckoning);
    nav.measure(Measurement::Ahrs {
        stamp: 1,
        rpy: [0.0; 3],
        rates: [0.0; 3],
    });
    let before = nav.estimate(1_000);
    assert!(!before.valid, "no fix yet");
    assert!(before.position_sigma[0] > 1000.0, "{before:?}");
    // The first GPS fix sets the horizontal position with its σ, in dead reckoning too.
    nav.measure(Measurement::Gps {
        stamp: 2_000,
        position: [12.0, -4.0],
    });
    let after = nav.estimate(3_000);
    assert!(after.valid);
    assert!((after.position[0] - 12.0).abs() < 1e-3 && (after.position[1] + 4.0).abs() < 1e-3);
    assert!((after.position_sigma[0] - 0.5).abs() < 0.01, "{after:?}");
    // A later fix 30 m away is an outlier: gated out, counted.
    let rejected = nav.stats().rejected;
    nav.measure(Measurement::Gps {
        stamp: 4_000,
        position: [42.0, -4.0],
    });
    assert_eq!(nav.stats().rejected, rejected + 1);
    assert!((nav.estimate(5_000).position[0] - 12.0).abs() < 0.01);
}
