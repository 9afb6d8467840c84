//! Control-step cost of the vehicle architecture (navigator update with one cycle's
//! measurements, primitives, cascades, allocation), so that the real-time budget is known.
//!
//! `cargo bench -p rauvi-vehicle --bench step_cost`

use std::hint::black_box;

use aal::{ActionMsg, ArgMsg};
use criterion::{Criterion, criterion_group, criterion_main};
use mission::Verb;
use vehicle::{
    Allocator, ControlParams, Controller, Measurement, Mode, Navigator, NavigatorParams,
    PrimitiveParams, ThrusterModel, VehicleArchitecture, VehicleIo,
};

/// A driver that hands out one 10 Hz cycle's worth of measurements (5 AHRS, 1 depth, the
/// DVL every other cycle, the altimeter every other cycle, a USBL fix every 15 cycles).
struct Fake {
    t: u64,
    k: u64,
}

impl VehicleIo for Fake {
    fn now(&self) -> u64 {
        self.t
    }
    /// No camera here: the vision's cost is `cargo bench -p rauvi-vision`.
    fn images(&mut self, _out: &mut Vec<vehicle::Image>) {}
    fn measurements(&mut self, out: &mut Vec<Measurement>) {
        self.k += 1;
        let t = self.t;
        for i in 0..5 {
            out.push(Measurement::Ahrs {
                stamp: t - 80_000_000 + i * 20_000_000,
                rpy: [0.0, 0.0, 0.3],
                rates: [0.0; 3],
            });
        }
        out.push(Measurement::Depth {
            stamp: t,
            depth: 10.0,
        });
        if self.k.is_multiple_of(2) {
            out.push(Measurement::Dvl {
                stamp: t,
                velocity: [0.3, 0.0, 0.0],
            });
            out.push(Measurement::Altitude {
                stamp: t,
                altitude: Some(3.0),
            });
        }
        if self.k.is_multiple_of(15) {
            out.push(Measurement::Usbl {
                stamp: t - 300_000_000,
                position: [0.03 * self.k as f64, 0.0, 10.0],
            });
        }
    }
    fn set_thrusters(&mut self, c: &[f64]) {
        black_box(c);
    }
    fn set_lights(&mut self, _: bool) {}
    fn set_camera(&mut self, _: bool) {}
}

fn bench(c: &mut Criterion) {
    let t = |p: [f64; 3], d: [f64; 3]| ThrusterModel {
        position: p,
        direction: d,
        max_thrust: 153.8,
    };
    let alloc = Allocator::new(vec![
        t([-0.33, -0.26, -0.02], [1.0, 0.0, 0.0]),
        t([-0.33, 0.26, -0.02], [1.0, 0.0, 0.0]),
        t([0.53, 0.0, -0.31], [0.0, 0.0, 1.0]),
        t([-0.58, 0.0, -0.31], [0.0, 0.0, 1.0]),
        t([-0.06, 0.03, -0.02], [0.0, 1.0, 0.0]),
    ]);
    let nav = Navigator::new(
        NavigatorParams::default(),
        Mode::Usbl,
        [0.0, 0.0, 10.0],
        0.5,
    );
    let mut arch = VehicleArchitecture::new(
        nav,
        Controller::new(ControlParams::default()),
        alloc,
        PrimitiveParams::default(),
    );
    let mut io = Fake {
        t: 1_000_000_000,
        k: 0,
    };
    for (task, name, args) in [
        (1, "Vehicle", vec![ArgMsg::symbol("ON").expect("short")]),
        (2, "KeepAltitude", vec![ArgMsg::number(3.0)]),
        (3, "StationKeeping", vec![]),
        (4, "WaterLeakage", vec![]),
        (5, "LowBattery", vec![ArgMsg::number(20.0)]),
    ] {
        let v = if task == 1 {
            Verb::Execute
        } else {
            Verb::Enable
        };
        let a = ActionMsg::new(task, v, name, &args).expect("fits");
        arch.handle(io.t, &a, &mut io);
    }
    c.bench_function("vehicle_step_keepaltitude_stationkeeping_2_monitors", |b| {
        b.iter(|| {
            io.t += 100_000_000;
            black_box(arch.step(io.t, &mut io))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
