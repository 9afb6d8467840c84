//! ARM 5E kinematics: forward kinematics from the DH table, inverse kinematics for a tool
//! position by damped least squares within the joint limits, and reach checks that fail
//! early and clearly.

use nalgebra::{Matrix3, Matrix4, SMatrix, Vector3};
use serde::{Deserialize, Serialize};

/// One DH row (KDL convention: `Rz(θ + offset)·Tz(d)·Tx(a)·Rx(α)`) and its limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dh {
    /// a (m).
    pub a: f64,
    /// α (rad).
    pub alpha: f64,
    /// d (m).
    pub d: f64,
    /// θ offset (rad).
    pub theta_offset: f64,
    /// Joint limits (rad).
    pub limits: [f64; 2],
}

/// The arm's geometry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmModel {
    /// Base frame position in the vehicle body frame (m).
    pub mount: [f64; 3],
    /// The joints, base to tip (the last one rotates the jaws about the tool axis).
    pub joints: Vec<Dh>,
}

/// Why a target cannot be reached.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// Farther than the arm reaches.
    #[error(
        "out of reach: the target is {distance:.2} m from the shoulder, the arm reaches {reach:.2} m"
    )]
    OutOfReach {
        /// Distance from the first joint.
        distance: f64,
        /// The arm's longest reach.
        reach: f64,
    },
    /// Within reach, but not within the joint limits.
    #[error("unreachable within the joint limits: {residual:.3} m short")]
    Limits {
        /// The remaining position error at the best solution.
        residual: f64,
    },
}

fn dh(a: f64, alpha: f64, d: f64, theta: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct, //
        st,
        ct * ca,
        -ct * sa,
        a * st, //
        0.0,
        sa,
        ca,
        d, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

impl ArmModel {
    /// The light-weight ARM 5E under the Girona 500's bow (the figures of the shipped vehicle
    /// description).
    pub fn arm5e() -> Self {
        use std::f64::consts::FRAC_PI_2;
        let j = |a, alpha, d, off: f64, lo: f64, hi: f64| Dh {
            a,
            alpha,
            d,
            theta_offset: off.to_radians(),
            limits: [lo.to_radians(), hi.to_radians()],
        };
        Self {
            mount: [0.6, 0.0, 0.35],
            joints: vec![
                j(0.08052, FRAC_PI_2, 0.0, 0.0, -90.0, 30.0),
                j(0.44278, 0.0, 0.0, 7.98, 0.0, 90.0),
                j(-0.083, FRAC_PI_2, 0.0, 113.0, 0.0, 120.0),
                j(0.0, 0.0, 0.49938, 0.0, -180.0, 180.0),
            ],
        }
    }

    /// The tool frame in the vehicle body frame: position and rotation.
    pub fn forward(&self, q: &[f64]) -> (Vector3<f64>, Matrix3<f64>) {
        let m = self.mount;
        let mut t = Matrix4::new_translation(&Vector3::new(m[0], m[1], m[2]));
        for (j, &qi) in self.joints.iter().zip(q) {
            t *= dh(j.a, j.alpha, j.d, qi + j.theta_offset);
        }
        (
            Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]),
            t.fixed_view::<3, 3>(0, 0).into_owned(),
        )
    }

    /// A point `along` metres out along the tool axis (the fingers' mid-length is 6 cm out),
    /// in the body frame.
    pub fn point(&self, q: &[f64], along: f64) -> Vector3<f64> {
        let (p, r) = self.forward(q);
        p + r.column(2) * along
    }

    /// The longest reach from the first joint's origin (m).
    pub fn reach(&self) -> f64 {
        self.joints.iter().map(|j| j.a.abs() + j.d.abs()).sum()
    }

    /// Joint angles that put the tool point at `target` (body frame), starting from `q0`:
    /// damped least squares on the first three joints, within their limits; the last joint
    /// (the jaws' rotation) is kept. Fails early when the target is beyond the reach.
    pub fn inverse(&self, target: Vector3<f64>, q0: &[f64]) -> Result<Vec<f64>, IkError> {
        self.inverse_point(target, q0, 0.0)
    }

    /// Joint angles that put the point `along` metres out on the tool axis at `target`.
    pub fn inverse_point(
        &self,
        target: Vector3<f64>,
        q0: &[f64],
        along: f64,
    ) -> Result<Vec<f64>, IkError> {
        let base = Vector3::from(self.mount);
        let distance = (target - base).norm();
        let reach = self.reach();
        if distance > reach {
            return Err(IkError::OutOfReach { distance, reach });
        }
        // From the current angles first (smooth tracking), then from mid-range poses.
        let mid = |k: usize, f: f64| {
            let l = self.joints[k].limits;
            l[0] + f * (l[1] - l[0])
        };
        let mut best = IkError::Limits { residual: f64::MAX };
        for seed in 0..4 {
            let mut q0 = q0.to_vec();
            if seed > 0 {
                let f = [0.5, 0.25, 0.75][seed - 1];
                for (k, qk) in q0.iter_mut().enumerate().take(3) {
                    *qk = mid(k, if k == 0 { 0.75 } else { f });
                }
            }
            match self.solve(target, &q0, along) {
                Ok(q) => return Ok(q),
                Err(IkError::Limits { residual }) => {
                    if let IkError::Limits { residual: r } = best
                        && residual < r
                    {
                        best = IkError::Limits { residual };
                    }
                }
                Err(e) => return Err(e),
            }
        }
        Err(best)
    }

    fn solve(&self, target: Vector3<f64>, q0: &[f64], along: f64) -> Result<Vec<f64>, IkError> {
        let mut q: Vec<f64> = q0.to_vec();
        let lambda = 0.05;
        let mut residual = f64::MAX;
        for _ in 0..200 {
            let p = self.point(&q, along);
            let e = target - p;
            residual = e.norm();
            if residual < 1e-4 {
                break;
            }
            // Numeric Jacobian of the position in the first three joints.
            let mut jac = SMatrix::<f64, 3, 3>::zeros();
            for k in 0..3 {
                let mut dq = q.clone();
                dq[k] += 1e-6;
                let pk = self.point(&dq, along);
                jac.set_column(k, &((pk - p) / 1e-6));
            }
            let jjt = jac * jac.transpose() + Matrix3::identity() * lambda * lambda;
            let Some(inv) = jjt.try_inverse() else { break };
            let step = jac.transpose() * inv * e;
            for k in 0..3 {
                let lim = self.joints[k].limits;
                q[k] = (q[k] + step[k].clamp(-0.2, 0.2)).clamp(lim[0], lim[1]);
            }
        }
        if residual > 0.01 {
            return Err(IkError::Limits { residual });
        }
        Ok(q)
    }

    /// The wrist angle (last joint) that turns the fingers' axis (the tool's y) to
    /// `heading` (rad, in the arm's base frame, about its z; modulo π: the fingers are
    /// symmetric) with the other joints at `q`, the solution nearest `q`'s own wrist
    /// angle. The tool is not vertical (it leans 35-40° in the grasp poses), so the
    /// heading is not the slew plus the wrist angle: it is found on the forward kinematics.
    pub fn wrist_for_heading(&self, q: &[f64], heading: f64) -> f64 {
        let n = self.joints.len();
        if n == 0 || q.len() < n {
            return 0.0;
        }
        let last = n - 1;
        let lim = self.joints[last].limits;
        // The fingers' heading error for wrist angle `w`, in (−π/2, π/2].
        let error = |w: f64| {
            let mut qq = q[..n].to_vec();
            qq[last] = w;
            let (_, r) = self.forward(&qq);
            let y = r.column(1);
            let e = (y[1].atan2(y[0]) - heading).rem_euclid(std::f64::consts::PI);
            if e > std::f64::consts::FRAC_PI_2 {
                e - std::f64::consts::PI
            } else {
                e
            }
        };
        const STEPS: usize = 72;
        let at = |k: usize| lim[0] + (lim[1] - lim[0]) * k as f64 / STEPS as f64;
        let mut best: Option<f64> = None;
        let mut prev = (at(0), error(at(0)));
        for k in 1..=STEPS {
            let w = at(k);
            let e = error(w);
            // A root, not the jump of the error at ±π/2.
            if prev.1.signum() != e.signum() && (prev.1 - e).abs() < 1.0 {
                let (mut a, mut b, mut ea) = (prev.0, w, prev.1);
                for _ in 0..40 {
                    let m = 0.5 * (a + b);
                    let em = error(m);
                    if em.signum() == ea.signum() {
                        a = m;
                        ea = em;
                    } else {
                        b = m;
                    }
                }
                let root = 0.5 * (a + b);
                if best.is_none_or(|r| (root - q[last]).abs() < (r - q[last]).abs()) {
                    best = Some(root);
                }
            }
            prev = (w, e);
        }
        best.unwrap_or(q[last])
    }
}
