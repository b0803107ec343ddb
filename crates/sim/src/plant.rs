//! Arm models for tests and the demo: `M(q) q'' + H(q, q') + G(q) + D(t, q, q') = v`.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// A rigid manipulator as the closed loop sees it.
pub trait Plant {
    fn dof(&self) -> usize;
    /// The inertia matrix `M(q)`, symmetric positive definite.
    fn inertia(&self, q: &[f64]) -> DMatrix<f64>;
    /// Coriolis and centrifugal forces `H(q, q')`.
    fn coriolis_centrifugal(&self, q: &[f64], qdot: &[f64]) -> DVector<f64>;
    /// Generalised gravity forces `G(q)`.
    fn gravity(&self, q: &[f64]) -> DVector<f64>;
    /// The external disturbance `D(t, q, q')`.
    fn disturbance(&self, t: f64, q: &[f64], qdot: &[f64]) -> DVector<f64>;
    /// The law that disturbance follows (for its bounds).
    fn disturbance_law(&self) -> &Disturbance;

    /// The range each joint moves in, where bounds are sampled.
    fn joint_limits(&self) -> Vec<(f64, f64)> {
        vec![(-std::f64::consts::PI, std::f64::consts::PI); self.dof()]
    }

    /// `q'' = M^-1 (v - H - G - D)`; NaN where the state is no longer finite.
    fn acceleration(&self, t: f64, q: &[f64], qdot: &[f64], v: &[f64]) -> DVector<f64> {
        let rhs = DVector::from_column_slice(v)
            - self.coriolis_centrifugal(q, qdot)
            - self.gravity(q)
            - self.disturbance(t, q, qdot);
        match self.inertia(q).cholesky() {
            Some(cholesky) => cholesky.solve(&rhs),
            None => DVector::from_element(q.len(), f64::NAN),
        }
    }

    /// As [`Plant::acceleration`], written into `out` (`n` entries). Models
    /// used in long closed loops override it with an allocation-free form.
    fn acceleration_into(&self, t: f64, q: &[f64], qdot: &[f64], v: &[f64], out: &mut [f64]) {
        out.copy_from_slice(self.acceleration(t, q, qdot, v).as_slice());
    }

    /// The parts of `F = M' q'' + H' + G'` (the time derivative of `M q'' + H + G`
    /// along the motion, the disturbance left out), by central differences.
    fn bias_rate(&self, q: &[f64], qdot: &[f64], qddot: &[f64]) -> BiasRate {
        let delta = 1e-6;
        let shifted = |x: &[f64], direction: &[f64], by: f64| -> Vec<f64> {
            x.iter().zip(direction).map(|(a, d)| a + by * d).collect()
        };
        let (q_plus, q_minus) = (shifted(q, qdot, delta), shifted(q, qdot, -delta));
        let (qdot_plus, qdot_minus) = (shifted(qdot, qddot, delta), shifted(qdot, qddot, -delta));
        let inertia_rate = (self.inertia(&q_plus) - self.inertia(&q_minus)) / (2.0 * delta);
        let coriolis_in_qdot = (self.coriolis_centrifugal(q, &qdot_plus)
            - self.coriolis_centrifugal(q, &qdot_minus))
            / (2.0 * delta);
        BiasRate {
            bilinear: inertia_rate * DVector::from_column_slice(qddot) + coriolis_in_qdot,
            cubic: (self.coriolis_centrifugal(&q_plus, qdot)
                - self.coriolis_centrifugal(&q_minus, qdot))
                / (2.0 * delta),
            linear: (self.gravity(&q_plus) - self.gravity(&q_minus)) / (2.0 * delta),
        }
    }

    /// The torque that gives acceleration `qddot` now: `M q'' + H + G + D`.
    fn inverse_dynamics(&self, t: f64, q: &[f64], qdot: &[f64], qddot: &[f64]) -> DVector<f64> {
        self.inertia(q) * DVector::from_column_slice(qddot)
            + self.coriolis_centrifugal(q, qdot)
            + self.gravity(q)
            + self.disturbance(t, q, qdot)
    }
}

/// `F` of (4) without the disturbance, split as the bound (5) splits it.
#[derive(Debug, Clone, PartialEq)]
pub struct BiasRate {
    /// `M' q'' + (dH/dq') q''`: bilinear in `(q', q'')`, bounded by `c3 ||q'|| ||q''||`.
    pub bilinear: DVector<f64>,
    /// `(dH/dq) q'`: cubic in `q'`, bounded by `c4 ||q'||^3`.
    pub cubic: DVector<f64>,
    /// `(dG/dq) q'`: linear in `q'`, bounded by `c5 ||q'||`.
    pub linear: DVector<f64>,
}

impl BiasRate {
    pub fn total(&self) -> DVector<f64> {
        &self.bilinear + &self.cubic + &self.linear
    }
}

/// One rigid link of a planar arm, turning about the joint at its base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// kg
    pub mass: f64,
    /// m, joint to joint
    pub length: f64,
    /// m, joint to centre of mass along the link
    pub center_of_mass: f64,
    /// kg m^2, about the centre of mass
    pub inertia: f64,
    /// kg m^2, reflected rotor inertia added to the joint
    pub rotor_inertia: f64,
}

impl Link {
    /// A uniform rod with its centre at half length.
    pub fn rod(mass: f64, length: f64, rotor_inertia: f64) -> Self {
        Link {
            mass,
            length,
            center_of_mass: length / 2.0,
            inertia: mass * length * length / 12.0,
            rotor_inertia,
        }
    }
}

/// `D_i(t, q) = A_i (1 + growth_rate t)^growth_power sin(w_i t + phi_i)
///  + position_coupling sin(q_i)`: unbounded in `t` whenever the growth is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Disturbance {
    /// `A_i`, N m
    pub amplitudes: Vec<f64>,
    pub growth_rate: f64,
    pub growth_power: f64,
    pub frequencies: Vec<f64>,
    pub phases: Vec<f64>,
    pub position_coupling: f64,
}

impl Disturbance {
    pub fn none(n: usize) -> Self {
        Disturbance {
            amplitudes: vec![0.0; n],
            growth_rate: 0.0,
            growth_power: 0.0,
            frequencies: vec![0.0; n],
            phases: vec![0.0; n],
            position_coupling: 0.0,
        }
    }

    /// docs/law.md section 7: `0.5 (1 + t) (sin 2t, cos 3t)`.
    pub fn section7() -> Self {
        Disturbance {
            amplitudes: vec![0.5, 0.5],
            growth_rate: 1.0,
            growth_power: 1.0,
            frequencies: vec![2.0, 3.0],
            phases: vec![0.0, std::f64::consts::FRAC_PI_2],
            position_coupling: 0.0,
        }
    }

    /// The same kind of disturbance on `n` joints, frequencies 2, 3, 4, ...
    pub fn growing(amplitudes: Vec<f64>, growth_rate: f64, growth_power: f64) -> Self {
        let n = amplitudes.len();
        Disturbance {
            amplitudes,
            growth_rate,
            growth_power,
            frequencies: (0..n).map(|i| 2.0 + i as f64).collect(),
            phases: (0..n).map(|i| 0.7 * i as f64).collect(),
            position_coupling: 0.0,
        }
    }

    fn growth(&self, t: f64) -> f64 {
        let base = 1.0 + self.growth_rate * t;
        if self.growth_power == 1.0 {
            return base;
        }
        base.powf(self.growth_power)
    }

    pub fn evaluate(&self, t: f64, q: &[f64]) -> DVector<f64> {
        let mut d = DVector::zeros(q.len());
        self.evaluate_into(t, q, d.as_mut_slice());
        d
    }

    pub fn evaluate_into(&self, t: f64, q: &[f64], out: &mut [f64]) {
        let growth = self.growth(t);
        for (i, (d, qi)) in out.iter_mut().zip(q).enumerate() {
            *d = self.amplitudes[i] * growth * (self.frequencies[i] * t + self.phases[i]).sin();
            if self.position_coupling != 0.0 {
                *d += self.position_coupling * qi.sin();
            }
        }
    }

    /// A bound on `||dD/dt||` from its explicit time dependence, as
    /// `alpha1_0 + alpha1_1 t`, valid on `[0, horizon]`: the chord of the convex
    /// bound when the growth is at least linear, its tangent at 0 otherwise.
    /// The `q`-dependent part is bounded by [`Disturbance::velocity_gain`] `||q'||`.
    pub fn derivative_bound(&self, horizon: f64) -> (f64, f64) {
        let amplitude_norm = self.amplitude_norm();
        let weighted_frequency_norm = self
            .amplitudes
            .iter()
            .zip(&self.frequencies)
            .map(|(a, w)| (a * w) * (a * w))
            .sum::<f64>()
            .sqrt();
        let growth_rate_at = |t: f64| {
            self.growth_power
                * self.growth_rate
                * (1.0 + self.growth_rate * t).powf(self.growth_power - 1.0)
        };
        let bound = |t: f64| {
            amplitude_norm * growth_rate_at(t).abs() + weighted_frequency_norm * self.growth(t)
        };
        self.linear_in_time(bound, horizon)
    }

    /// A bound on `||D||` as `alpha0_0 + alpha0_1 t` on `[0, horizon]`, the
    /// `q`-dependent part included at its largest.
    pub fn magnitude_bound(&self, horizon: f64) -> (f64, f64) {
        let amplitude_norm = self.amplitude_norm();
        let coupling = self.position_coupling.abs() * (self.amplitudes.len() as f64).sqrt();
        self.linear_in_time(|t| amplitude_norm * self.growth(t) + coupling, horizon)
    }

    fn amplitude_norm(&self) -> f64 {
        self.amplitudes.iter().map(|a| a * a).sum::<f64>().sqrt()
    }

    /// `(value at 0, slope)` of a line above `bound` on `[0, horizon]`, for a
    /// bound that is convex in `t` when the growth is at least linear (the
    /// chord) and concave otherwise (the tangent at 0).
    fn linear_in_time(&self, bound: impl Fn(f64) -> f64, horizon: f64) -> (f64, f64) {
        let at_zero = bound(0.0);
        let slope = if self.growth_power >= 1.0 {
            (bound(horizon) - at_zero) / horizon
        } else {
            let dt = 1e-6;
            (bound(dt) - at_zero) / dt
        };
        (at_zero, slope.max(0.0))
    }

    pub fn velocity_gain(&self) -> f64 {
        self.position_coupling.abs()
    }
}

/// An `n`-link serial arm of revolute joints moving in a vertical plane (set
/// `gravity = 0` for a horizontal one). Joint angles are relative; the first is
/// measured from the horizontal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanarArm {
    pub links: Vec<Link>,
    /// m/s^2
    pub gravity: f64,
    pub disturbance: Disturbance,
}

struct Kinematics {
    /// Unit vector along each link.
    along: Vec<[f64; 2]>,
    /// Joint positions (joint i at the base of link i).
    joints: Vec<[f64; 2]>,
    /// Centres of mass.
    centers: Vec<[f64; 2]>,
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}

fn scale(k: f64, a: [f64; 2]) -> [f64; 2] {
    [k * a[0], k * a[1]]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

impl PlanarArm {
    /// A nominal model of this arm: link `i`'s mass and inertias multiplied by
    /// `scales[i]`.
    pub fn with_mass_scales(&self, scales: &[f64]) -> PlanarArm {
        assert_eq!(scales.len(), self.links.len(), "one scale per link");
        let mut model = self.clone();
        for (link, &scale) in model.links.iter_mut().zip(scales) {
            link.mass *= scale;
            link.inertia *= scale;
            link.rotor_inertia *= scale;
        }
        model
    }

    /// This arm with a point mass of `mass` kg at the tip of its last link.
    pub fn with_tip_payload(&self, mass: f64) -> PlanarArm {
        let mut arm = self.clone();
        if let Some(link) = arm.links.last_mut() {
            let total = link.mass + mass;
            let center = (link.mass * link.center_of_mass + mass * link.length) / total;
            link.inertia += link.mass * (link.center_of_mass - center).powi(2)
                + mass * (link.length - center).powi(2);
            link.mass = total;
            link.center_of_mass = center;
        }
        arm
    }

    /// The arm of docs/law.md section 7: m = (2, 1) kg, l = (1, 0.8) m, rods,
    /// 0.5 kg m^2 rotor inertia per joint, gravity, the growing disturbance.
    pub fn section7() -> Self {
        PlanarArm {
            links: vec![Link::rod(2.0, 1.0, 0.5), Link::rod(1.0, 0.8, 0.5)],
            gravity: 9.81,
            disturbance: Disturbance::section7(),
        }
    }

    /// `n` rods whose mass and length shrink geometrically from the base:
    /// link i has mass `base_mass * mass_ratio^i` and length `base_length * length_ratio^i`.
    /// Each joint's disturbance amplitude is 0.05 N m per kg it carries.
    pub fn tapered(
        n: usize,
        base_mass: f64,
        mass_ratio: f64,
        base_length: f64,
        length_ratio: f64,
        rotor_inertia: f64,
    ) -> Self {
        let links: Vec<Link> = (0..n)
            .map(|i| {
                Link::rod(
                    base_mass * mass_ratio.powi(i as i32),
                    base_length * length_ratio.powi(i as i32),
                    rotor_inertia,
                )
            })
            .collect();
        let carried = (0..n)
            .map(|i| 0.05 * links[i..].iter().map(|link| link.mass).sum::<f64>())
            .collect();
        PlanarArm {
            links,
            gravity: 9.81,
            disturbance: Disturbance::growing(carried, 1.0, 1.0),
        }
    }

    fn kinematics(&self, q: &[f64]) -> Kinematics {
        let n = self.links.len();
        let mut k = Kinematics {
            along: Vec::with_capacity(n),
            joints: Vec::with_capacity(n),
            centers: Vec::with_capacity(n),
        };
        let (mut angle, mut joint) = (0.0, [0.0, 0.0]);
        for (link, qi) in self.links.iter().zip(q) {
            angle += qi;
            let along = [angle.cos(), angle.sin()];
            k.along.push(along);
            k.joints.push(joint);
            k.centers.push([
                joint[0] + link.center_of_mass * along[0],
                joint[1] + link.center_of_mass * along[1],
            ]);
            joint = [
                joint[0] + link.length * along[0],
                joint[1] + link.length * along[1],
            ];
        }
        k
    }

    /// Recursive Newton-Euler: joint torques for the motion (q, q', q'') with the
    /// given gravity and no disturbance or rotor inertia.
    fn newton_euler(&self, q: &[f64], qdot: &[f64], qddot: &[f64], gravity: f64) -> DVector<f64> {
        let n = self.links.len();
        let k = self.kinematics(q);
        let (mut omega, mut alpha) = (0.0, 0.0);
        // Gravity enters as an upward acceleration of the base.
        let mut joint_acceleration = [0.0, gravity];
        let mut center_acceleration = Vec::with_capacity(n);
        let mut angular_acceleration = Vec::with_capacity(n);
        for (i, link) in self.links.iter().enumerate() {
            omega += qdot[i];
            alpha += qddot[i];
            let along = k.along[i];
            let normal = [-along[1], along[0]];
            let at = |r: f64, base: [f64; 2]| {
                [
                    base[0] + alpha * r * normal[0] - omega * omega * r * along[0],
                    base[1] + alpha * r * normal[1] - omega * omega * r * along[1],
                ]
            };
            center_acceleration.push(at(link.center_of_mass, joint_acceleration));
            angular_acceleration.push(alpha);
            joint_acceleration = at(link.length, joint_acceleration);
        }
        let mut torques = DVector::zeros(n);
        let (mut force_on_next, mut torque_on_next) = ([0.0, 0.0], 0.0);
        for i in (0..n).rev() {
            let link = &self.links[i];
            let net_force = scale(link.mass, center_acceleration[i]);
            let torque = torque_on_next
                + link.inertia * angular_acceleration[i]
                + cross(sub(k.centers[i], k.joints[i]), net_force)
                + cross(scale(link.length, k.along[i]), force_on_next);
            torques[i] = torque;
            force_on_next = add(force_on_next, net_force);
            torque_on_next = torque;
        }
        torques
    }
}

/// The largest arm [`PlanarArm::acceleration_into`] computes on the stack; larger
/// ones take the allocating path.
pub const STACK_DOF: usize = 16;

impl PlanarArm {
    /// `q''` with no allocation: the same composite-inertia `M` and Newton-Euler
    /// `H + G` (one pass: zero `q''`, gravity as a base acceleration) as the
    /// methods of [`Plant`], solved by an in-place `L D L^T` factorization, on
    /// arrays of `N >= n` entries.
    fn acceleration_in<const N: usize>(
        &self,
        t: f64,
        q: &[f64],
        qdot: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) {
        let n = self.links.len();
        let mut along = [[0.0; 2]; N];
        let mut joints = [[0.0; 2]; N];
        let mut centers = [[0.0; 2]; N];
        let (mut angle, mut joint) = (0.0, [0.0, 0.0]);
        for (i, link) in self.links.iter().enumerate() {
            angle += q[i];
            let (sin, cos) = angle.sin_cos();
            along[i] = [cos, sin];
            joints[i] = joint;
            centers[i] = [
                joint[0] + link.center_of_mass * cos,
                joint[1] + link.center_of_mass * sin,
            ];
            joint = [joint[0] + link.length * cos, joint[1] + link.length * sin];
        }

        let mut inertia = [[0.0; N]; N];
        for i in 0..n {
            for j in 0..=i {
                inertia[i][j] = self.links[i..n]
                    .iter()
                    .zip(&centers[i..n])
                    .map(|(link, &center)| {
                        link.mass * dot(sub(center, joints[i]), sub(center, joints[j]))
                            + link.inertia
                    })
                    .sum();
            }
            inertia[i][i] += self.links[i].rotor_inertia;
        }

        // Forward pass: accelerations of centres and joints with q'' = 0.
        let mut center_acceleration = [[0.0; 2]; N];
        let (mut omega, mut joint_acceleration) = (0.0, [0.0, self.gravity]);
        for (i, link) in self.links.iter().enumerate() {
            omega += qdot[i];
            let centripetal = omega * omega;
            center_acceleration[i] = [
                joint_acceleration[0] - centripetal * link.center_of_mass * along[i][0],
                joint_acceleration[1] - centripetal * link.center_of_mass * along[i][1],
            ];
            joint_acceleration = [
                joint_acceleration[0] - centripetal * link.length * along[i][0],
                joint_acceleration[1] - centripetal * link.length * along[i][1],
            ];
        }
        // Backward pass: joint torques H + G, subtracted from v - D.
        self.disturbance.evaluate_into(t, q, out);
        let (mut force_on_next, mut torque_on_next) = ([0.0, 0.0], 0.0);
        for i in (0..n).rev() {
            let link = &self.links[i];
            let net_force = scale(link.mass, center_acceleration[i]);
            let torque = torque_on_next
                + cross(sub(centers[i], joints[i]), net_force)
                + cross(scale(link.length, along[i]), force_on_next);
            out[i] = v[i] - torque - out[i];
            force_on_next = add(force_on_next, net_force);
            torque_on_next = torque;
        }

        // M = L D L^T (unit L in the lower triangle; no square roots), then
        // L y = rhs, x = L^-T D^-1 y.
        let (mut diagonal_of, mut inverse_diagonal) = ([0.0; N], [0.0; N]);
        for j in 0..n {
            let mut diagonal = inertia[j][j];
            for k in 0..j {
                diagonal -= inertia[j][k] * inertia[j][k] * diagonal_of[k];
            }
            // Not positive (or NaN): the state has left the finite range.
            if diagonal.is_nan() || diagonal <= 0.0 {
                out[..n].fill(f64::NAN);
                return;
            }
            diagonal_of[j] = diagonal;
            inverse_diagonal[j] = 1.0 / diagonal;
            for i in j + 1..n {
                let mut l_ij = inertia[i][j];
                for k in 0..j {
                    l_ij -= inertia[i][k] * inertia[j][k] * diagonal_of[k];
                }
                inertia[i][j] = l_ij * inverse_diagonal[j];
            }
        }
        for i in 0..n {
            for k in 0..i {
                out[i] -= inertia[i][k] * out[k];
            }
        }
        for i in 0..n {
            out[i] *= inverse_diagonal[i];
        }
        for i in (0..n).rev() {
            for k in i + 1..n {
                out[i] -= inertia[k][i] * out[k];
            }
        }
    }
}

impl Plant for PlanarArm {
    fn dof(&self) -> usize {
        self.links.len()
    }

    /// On the stack up to [`STACK_DOF`] joints, with arrays sized to the arm
    /// (small arms do not pay for clearing large ones); allocating beyond.
    fn acceleration_into(&self, t: f64, q: &[f64], qdot: &[f64], v: &[f64], out: &mut [f64]) {
        match self.links.len() {
            0..=2 => self.acceleration_in::<2>(t, q, qdot, v, out),
            3..=4 => self.acceleration_in::<4>(t, q, qdot, v, out),
            5..=8 => self.acceleration_in::<8>(t, q, qdot, v, out),
            9..=STACK_DOF => self.acceleration_in::<STACK_DOF>(t, q, qdot, v, out),
            _ => out.copy_from_slice(self.acceleration(t, q, qdot, v).as_slice()),
        }
    }

    /// `M_ij = sum over links k >= max(i, j) of m_k (c_k - p_i).(c_k - p_j) + I_k`,
    /// plus the rotor inertia on the diagonal.
    fn inertia(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.links.len();
        let k = self.kinematics(q);
        DMatrix::from_fn(n, n, |i, j| {
            let from = i.max(j);
            let links: f64 = (from..n)
                .map(|l| {
                    let link = &self.links[l];
                    link.mass
                        * dot(
                            sub(k.centers[l], k.joints[i]),
                            sub(k.centers[l], k.joints[j]),
                        )
                        + link.inertia
                })
                .sum();
            links
                + if i == j {
                    self.links[i].rotor_inertia
                } else {
                    0.0
                }
        })
    }

    fn coriolis_centrifugal(&self, q: &[f64], qdot: &[f64]) -> DVector<f64> {
        self.newton_euler(q, qdot, &vec![0.0; q.len()], 0.0)
    }

    fn gravity(&self, q: &[f64]) -> DVector<f64> {
        let zeros = vec![0.0; q.len()];
        self.newton_euler(q, &zeros, &zeros, self.gravity)
    }

    fn disturbance_law(&self) -> &Disturbance {
        &self.disturbance
    }

    fn disturbance(&self, t: f64, q: &[f64], _qdot: &[f64]) -> DVector<f64> {
        self.disturbance.evaluate(t, q)
    }
}
