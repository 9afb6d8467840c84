//! The vehicle architecture closing its loops on the simulator's noisy sensors (never its
//! ground truth): navigation error with and without USBL over ten minutes, station keeping in
//! a 0.2 m/s current.

use bridge::{SimDrivers, allocator};
use sim::{Scenario, Simulation, VehicleParams};
use vehicle::{
    Allocator, ControlParams, Controller, Goal, Measurement, Mode, NavState, Navigator,
    NavigatorParams, Setpoint, VehicleIo,
};

struct Run {
    /// The simulator behind the vehicle's driver interface.
    drivers: SimDrivers,
    nav: Navigator,
    ctl: Controller,
    alloc: Allocator,
    inbox: Vec<Measurement>,
}

impl Run {
    fn new(scenario: Scenario, mode: Mode) -> Self {
        Self::with(scenario, mode, None, ControlParams::default())
    }

    fn with(
        scenario: Scenario,
        mode: Mode,
        arm: Option<sim::ArmParams>,
        control: ControlParams,
    ) -> Self {
        let start = scenario.start;
        let p = VehicleParams::girona500();
        let alloc = allocator(&p);
        Self {
            drivers: SimDrivers::new(Simulation::new(scenario, p, arm).expect("valid")),
            nav: Navigator::new(NavigatorParams::default(), mode, start, 0.5),
            ctl: Controller::new(control),
            alloc,
            inbox: Vec::new(),
        }
    }

    /// Runs `seconds` with the controller at 10 Hz towards `goal(t, nav)`; calls `each` with
    /// the estimate and the truth at every control step.
    fn run(
        &mut self,
        seconds: f64,
        mut goal: impl FnMut(f64, &NavState) -> Goal,
        mut each: impl FnMut(f64, &NavState, &sim::VehicleTruth),
    ) {
        let rate = self.drivers.sim.scenario().physics_rate;
        let per_control = (rate / 10.0) as usize;
        let steps = (seconds * rate) as usize;
        for k in 0..steps {
            self.drivers.physics(1);
            if k.is_multiple_of(per_control) {
                self.drivers.vehicle().measurements(&mut self.inbox);
                for m in self.inbox.drain(..) {
                    self.nav.measure(m);
                }
                let now = self.drivers.sim.time_ns();
                let est = self.nav.estimate(now);
                let t = now as f64 * 1e-9;
                let g = goal(t, &est);
                let wrench = self.ctl.wrench(&g, &est, 0.1);
                let thrusts = self.alloc.thrusts(wrench);
                let cmds = self.alloc.commands(&thrusts);
                self.drivers.sim.sim_mut().set_thrusters(&cmds).expect("5");
                each(t, &est, &self.drivers.sim.sim().vehicle());
            }
        }
    }
}

fn scenario(current: [f64; 3]) -> Scenario {
    let mut s = Scenario::default_scenario().expect("default");
    s.start = [0.0, 0.0, 8.0];
    s.seabed_depth = 12.0;
    s.current = current;
    s.object = None;
    s
}

fn err2(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[test]
fn station_keeping_holds_position_and_heading_in_a_current() {
    let mut run = Run::new(scenario([0.2, 0.0, 0.0]), Mode::Usbl);
    let goal = |_: f64, _: &NavState| Goal {
        north_east: Some([0.0, 0.0]),
        horizontal_velocity: [0.0; 2],
        depth: Setpoint::Position(8.0),
        yaw: Setpoint::Position(0.5),
    };
    let (mut sum, mut n, mut max, mut yaw_max, mut depth_max) = (0.0, 0.0, 0.0f64, 0.0f64, 0.0f64);
    run.run(180.0, goal, |t, _, truth| {
        if t > 60.0 {
            let e = err2(truth.position, [0.0, 0.0, 0.0]);
            sum += e;
            n += 1.0;
            max = max.max(e);
            yaw_max = yaw_max.max((truth.rpy[2] - 0.5).abs());
            depth_max = depth_max.max((truth.position[2] - 8.0).abs());
        }
    });
    let mean = sum / n;
    eprintln!(
        "station keeping, 0.2 m/s current, 60–180 s: position error mean {mean:.3} m, max {max:.3} m; yaw error max {:.2}°; depth error max {depth_max:.3} m",
        yaw_max.to_degrees()
    );
    assert!(mean < 0.3 && max < 0.8, "mean {mean}, max {max}");
    assert!(yaw_max < 3f64.to_radians(), "yaw {yaw_max}");
    assert!(depth_max < 0.2, "depth {depth_max}");
}

/// The largest pitch (rad) while holding station 1.25 m above the seabed in a 0.3 m/s
/// current from ahead and to port, the arm reaching out and down to 1.2 m below (as it
/// does for a grasp), with these gains.
fn pitch_with_the_arm_out(control: ControlParams) -> f64 {
    let mut s = scenario([0.15, 0.26, 0.0]);
    s.start = [0.0, 0.0, 10.75];
    let mut run = Run::with(s, Mode::Usbl, Some(sim::ArmParams::arm5e()), control);
    let reach = [-0.15, 1.2, 0.55, 0.15];
    let goal = |_: f64, _: &NavState| Goal {
        north_east: Some([0.0, 0.0]),
        horizontal_velocity: [0.0; 2],
        depth: Setpoint::Position(10.75),
        yaw: Setpoint::Position(-0.3),
    };
    let mut worst = 0.0f64;
    for k in 0..60 {
        // The arm's joints driven towards the reach, one second at a time.
        let q = run.drivers.sim.sim().arm_angles();
        let speeds: Vec<f64> = q
            .iter()
            .zip(reach)
            .map(|(a, b)| (0.8 * (b - a)).clamp(-0.3, 0.3))
            .collect();
        run.drivers
            .sim
            .sim_mut()
            .set_arm_velocities(&speeds)
            .expect("4 joints");
        run.run(1.0, goal, |t, _, truth| {
            if k >= 10 && t > 10.0 {
                worst = worst.max(truth.rpy[1].abs());
            }
        });
    }
    worst
}

#[test]
fn the_pitch_hold_keeps_the_vehicle_level_with_the_arm_out_in_a_current() {
    let held = pitch_with_the_arm_out(ControlParams::default());
    let free = pitch_with_the_arm_out(ControlParams {
        pitch: [0.0; 3],
        ..ControlParams::default()
    });
    eprintln!(
        "arm out in a 0.3 m/s current: pitch up to {:.1}° held, {:.1}° without the hold",
        held.to_degrees(),
        free.to_degrees()
    );
    assert!(held < 2.5f64.to_radians(), "{:.1}°", held.to_degrees());
    // Without it: 4.1° here (and 11° in a grasp attempt whose jaws met the seabed).
    assert!(
        free > 3.5f64.to_radians() && free > 1.5 * held,
        "{:.1}° against {:.1}°",
        free.to_degrees(),
        held.to_degrees()
    );
}

/// A ten-minute lawnmower, navigated with USBL and in dead reckoning on the same sensors.
#[test]
fn navigation_error_over_ten_minutes_with_and_without_usbl() {
    let mut figures = Vec::new();
    for mode in [Mode::Usbl, Mode::DeadReckoning] {
        let mut run = Run::new(scenario([0.05, 0.02, 0.0]), mode);
        // Legs of 40 m north and south, 5 m apart.
        let waypoint = |t: f64| {
            let leg = (t / 75.0) as usize;
            let north = if leg.is_multiple_of(2) { 40.0 } else { 0.0 };
            [north, 5.0 * (leg as f64 + 1.0) / 2.0]
        };
        let (mut sum, mut n, mut max, mut last) = (0.0, 0.0, 0.0f64, 0.0);
        let mut travelled = 0.0;
        let mut prev: Option<[f64; 3]> = None;
        run.run(
            600.0,
            |t, nav| {
                let [wn, we] = waypoint(t);
                let heading = (we - nav.position[1]).atan2(wn - nav.position[0]);
                Goal {
                    north_east: Some([wn, we]),
                    horizontal_velocity: [0.0; 2],
                    depth: Setpoint::Position(8.0),
                    yaw: Setpoint::Position(heading),
                }
            },
            |_, est, truth| {
                let e = err2(est.position, truth.position);
                if let Some(p) = prev {
                    travelled += err2(p, truth.position);
                }
                prev = Some(truth.position);
                sum += e;
                n += 1.0;
                max = max.max(e);
                last = e;
            },
        );
        let stats = run.nav.stats();
        eprintln!(
            "{mode:?}: navigation error over 600 s ({travelled:.0} m travelled) mean {:.3} m, max {max:.3} m, final {last:.3} m; {} applied, {} rejected, {} USBL ignored",
            sum / n,
            stats.applied,
            stats.rejected,
            stats.ignored
        );
        figures.push((mode, sum / n, max, last, travelled));
    }
    let (usbl, dr) = (figures[0], figures[1]);
    assert!(usbl.1 < 0.5 && usbl.2 < 1.5, "USBL-aided {usbl:?}");
    // Dead reckoning drifts (DVL scale error, AHRS heading bias), boundedly: under 1 % of
    // the distance travelled.
    assert!(dr.4 > 200.0, "the lawnmower was flown: {dr:?}");
    assert!(dr.2 < 0.01 * dr.4, "dead reckoning {dr:?}");
    assert!(dr.1 > usbl.1, "USBL helps: {usbl:?} vs {dr:?}");
}
