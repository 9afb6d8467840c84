//! Control-step cost of the arm architecture while `ReachTarget` tracks a target (the inverse
//! kinematics is solved every step) — the real-time budget of the arm task.
//!
//! `cargo bench -p rauvi-arm --bench step_cost`

use std::hint::black_box;

use aal::{ActionMsg, ArgMsg};
use arm::{ArmArchitecture, ArmIo, ArmModel, ArmPrimitiveParams, ArmReading, VehiclePose};
use criterion::{Criterion, criterion_group, criterion_main};
use mission::Verb;

struct Fake {
    t: u64,
    q: [f64; 4],
}

impl ArmIo for Fake {
    fn readings(&mut self, out: &mut Vec<ArmReading>) {
        out.push(ArmReading {
            stamp: self.t,
            joints: self.q,
            opening: 0.2,
            contact: [false; 2],
            force: [0.0; 3],
        });
    }
    fn set_joint_velocities(&mut self, v: &[f64]) {
        // Integrate the commands so that the arm moves between steps.
        for (q, v) in self.q.iter_mut().zip(v) {
            *q += v * 0.05;
        }
    }
    fn set_jaw_velocity(&mut self, v: f64) {
        black_box(v);
    }
}

fn bench(c: &mut Criterion) {
    let mut arch = ArmArchitecture::new(ArmModel::arm5e(), ArmPrimitiveParams::default());
    let mut io = Fake {
        t: 0,
        q: [0.0, 0.1, 0.1, 0.0],
    };
    let on = ActionMsg::new(
        1,
        Verb::Execute,
        "Manipulator",
        &[ArgMsg::symbol("ON").expect("s")],
    )
    .expect("fits");
    arch.handle(0, &on, &mut io);
    let pose = VehiclePose {
        position: [11.15, -4.0, 10.67],
        rpy: [0.0, 0.0, 0.0],
        altitude: Some(1.33),
        target: None,
    };
    let mut task = 2;
    c.bench_function("arm_step_reach_target_ik", |b| {
        b.iter(|| {
            io.t += 50_000_000;
            if arch.active_tasks().is_empty() {
                // Restart the reach from the stowed pose when it ends.
                io.q = [0.0, 0.1, 0.1, 0.0];
                task += 1;
                let a = ActionMsg::new(
                    task,
                    Verb::Enable,
                    "ReachTarget",
                    &[ArgMsg::number(12.0), ArgMsg::number(-4.0)],
                )
                .expect("fits");
                arch.handle(io.t, &a, &mut io);
            }
            black_box(arch.step(io.t, &mut io, Some(&pose)))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
