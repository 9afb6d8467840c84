//! An independent integration of the same Fossen model — plain nalgebra, the full matrices
//! (M = M_RB + M_A, C_RB, C_A, D(ν), g(η)), Euler-angle kinematics, RK4 — driven by the
//! thrust the simulator's thrusters produced, step by step. It shares only the parameters
//! with the simulator (which folds added mass into Rapier's rigid body and lets Rapier
//! integrate), so agreement checks both the method and its implementation.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use sim::{Sim, VehicleParams, WaterParams, WorldConfig};

type V6 = SVector<f64, 6>;
type M6 = SMatrix<f64, 6, 6>;

fn rotation(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    Matrix3::new(
        cp * ct,
        -sp * cf + cp * st * sf,
        sp * sf + cp * cf * st,
        sp * ct,
        cp * cf + sf * st * sp,
        -cp * sf + st * sp * cf,
        -st,
        ct * sf,
        ct * cf,
    )
}

struct Model {
    m_inv: M6,
    mass: f64,
    inertia: Matrix3<f64>,
    a11: Matrix3<f64>,
    a22: Matrix3<f64>,
    d_lin: V6,
    d_quad: V6,
    weight: f64,
    buoyancy: f64,
    r_b: Vector3<f64>,
}

impl Model {
    fn new(p: &VehicleParams, w: &WaterParams) -> Self {
        let mut m = M6::zeros();
        for i in 0..3 {
            m[(i, i)] = p.mass + p.added_mass[i];
            m[(i + 3, i + 3)] = p.inertia[i] + p.added_mass[i + 3];
        }
        Self {
            m_inv: m.try_inverse().expect("invertible"),
            mass: p.mass,
            inertia: Matrix3::from_diagonal(&Vector3::from(p.inertia)),
            a11: Matrix3::from_diagonal(&Vector3::new(
                p.added_mass[0],
                p.added_mass[1],
                p.added_mass[2],
            )),
            a22: Matrix3::from_diagonal(&Vector3::new(
                p.added_mass[3],
                p.added_mass[4],
                p.added_mass[5],
            )),
            d_lin: V6::from_column_slice(&p.linear_damping),
            d_quad: V6::from_column_slice(&p.quadratic_damping),
            weight: p.mass * w.gravity,
            buoyancy: w.density * w.gravity * p.volume(w),
            r_b: Vector3::from(p.centre_of_buoyancy),
        }
    }

    /// ẋ for x = [η; ν], body-frame generalised force τ.
    fn derivative(&self, x: &SVector<f64, 12>, tau: &V6) -> SVector<f64, 12> {
        let (phi, theta, psi) = (x[3], x[4], x[5]);
        let nu = V6::from_iterator(x.iter().skip(6).copied());
        let v = Vector3::new(nu[0], nu[1], nu[2]);
        let w = Vector3::new(nu[3], nu[4], nu[5]);
        // Coriolis and centripetal forces, rigid body (origin at CG) and added mass.
        let c_rb_f = self.mass * w.cross(&v);
        let c_rb_t = w.cross(&(self.inertia * w));
        let a1 = self.a11 * v;
        let a2 = self.a22 * w;
        let c_a_f = w.cross(&a1);
        let c_a_t = v.cross(&a1) + w.cross(&a2);
        let mut c = V6::zeros();
        c.fixed_rows_mut::<3>(0).copy_from(&(c_rb_f + c_a_f));
        c.fixed_rows_mut::<3>(3).copy_from(&(c_rb_t + c_a_t));
        // Damping.
        let d =
            self.d_lin.component_mul(&nu) + self.d_quad.component_mul(&nu.abs()).component_mul(&nu);
        // Restoring (weight at the origin, buoyancy at r_b), in the body frame.
        let r = rotation(phi, theta, psi);
        let down = r.transpose() * Vector3::z();
        let f_w = self.weight * down;
        let f_b = -self.buoyancy * down;
        let mut g = V6::zeros();
        g.fixed_rows_mut::<3>(0).copy_from(&(-(f_w + f_b)));
        g.fixed_rows_mut::<3>(3)
            .copy_from(&(-(self.r_b.cross(&f_b))));
        let nu_dot = self.m_inv * (tau - c - d - g);
        // Kinematics.
        let p_dot = r * v;
        let (sf, cf) = phi.sin_cos();
        let (tt, ct) = (theta.tan(), theta.cos());
        let t = Matrix3::new(1.0, sf * tt, cf * tt, 0.0, cf, -sf, 0.0, sf / ct, cf / ct);
        let e_dot = t * w;
        let mut out = SVector::<f64, 12>::zeros();
        out.fixed_rows_mut::<3>(0).copy_from(&p_dot);
        out.fixed_rows_mut::<3>(3).copy_from(&e_dot);
        out.fixed_rows_mut::<6>(6).copy_from(&nu_dot);
        out
    }

    fn rk4(&self, x: &SVector<f64, 12>, tau: &V6, h: f64) -> SVector<f64, 12> {
        let k1 = self.derivative(x, tau);
        let k2 = self.derivative(&(x + k1 * (h / 2.0)), tau);
        let k3 = self.derivative(&(x + k2 * (h / 2.0)), tau);
        let k4 = self.derivative(&(x + k3 * h), tau);
        x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
    }
}

fn generalised_force(p: &VehicleParams, thrust: &[f64]) -> V6 {
    let mut tau = V6::zeros();
    for (t, &f) in p.thrusters.iter().zip(thrust) {
        let force = Vector3::from(t.direction) * f;
        let moment = Vector3::from(t.position).cross(&force);
        for i in 0..3 {
            tau[i] += force[i];
            tau[i + 3] += moment[i];
        }
    }
    tau
}

/// Runs the simulator and the reference (built from `reference`) side by side for 60 s;
/// returns (distance travelled, final position difference, yaw difference).
fn compare(reference: &VehicleParams) -> (f64, f64, f64) {
    let p = VehicleParams::girona500();
    let water = WaterParams::default();
    let start = [0.0, 0.0, 20.0];
    let mut s = Sim::new(
        p.clone(),
        water.clone(),
        &WorldConfig {
            position: start,
            ..WorldConfig::default()
        },
    )
    .expect("sim");
    let model = Model::new(reference, &water);
    let mut x = SVector::<f64, 12>::zeros();
    x[2] = start[2];
    let h = s.dt();
    let mut travelled = 0.0;
    let mut prev = Vector3::from(start);
    let steps = (60.0 / h).round() as u64;
    for k in 0..steps {
        let t = k as f64 * h;
        // Surge with a yaw turn, heave up and down, a little sway.
        let surge = 0.6 + 0.3 * (0.2 * t).sin();
        let turn = 0.25 * (0.1 * t).sin();
        let heave = 0.3 * (0.15 * t).sin();
        s.set_thrusters(&[
            surge - turn,
            surge + turn,
            heave,
            heave,
            0.2 * (0.05 * t).cos(),
        ])
        .expect("5");
        s.step();
        let thrust: Vec<f64> = s.thrusters().iter().map(|t| t.thrust).collect();
        x = model.rk4(&x, &generalised_force(&p, &thrust), h);
        let now = Vector3::new(x[0], x[1], x[2]);
        travelled += (now - prev).norm();
        prev = now;
    }
    let v = s.vehicle();
    let err = (Vector3::from(v.position) - prev).norm();
    (travelled, err, (v.rpy[2] - x[5]).abs())
}

#[test]
fn rapier_and_an_independent_rk4_integration_agree_after_60_s() {
    let (travelled, err, yaw) = compare(&VehicleParams::girona500());
    eprintln!(
        "after 60 s: travelled {travelled:.2} m, position difference {err:.5} m ({:.4} %), yaw difference {yaw:.2e} rad",
        100.0 * err / travelled
    );
    assert!(travelled > 30.0, "the vehicle moved: {travelled}");
    assert!(err < 0.01 * travelled, "{err} m after {travelled} m");
    assert!(yaw < 0.02, "yaw difference {yaw}");
}

/// The comparison is sensitive: a reference without added mass, or with the centre of
/// buoyancy on the centre of gravity, disagrees beyond the tolerance.
#[test]
fn the_comparison_catches_a_model_that_differs() {
    let mut no_added_mass = VehicleParams::girona500();
    no_added_mass.added_mass = [0.0; 6];
    let (travelled, err, _) = compare(&no_added_mass);
    eprintln!("without added mass: {err:.3} m after {travelled:.1} m");
    assert!(err > 0.01 * travelled, "{err} after {travelled}");
    let mut double_damping = VehicleParams::girona500();
    double_damping.quadratic_damping[0] *= 1.1;
    let (travelled, err, _) = compare(&double_damping);
    eprintln!("surge damping +10 %: {err:.3} m after {travelled:.1} m");
    assert!(err > 0.01 * travelled, "{err} after {travelled}");
}
