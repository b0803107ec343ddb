//! The algorithms of Featherstone's "Rigid Body Dynamics Algorithms" on a
//! [`Model`], in a [`Data`] that holds every intermediate quantity, so that
//! nothing is allocated after [`Data::new`].
//!
//! They work in body frames turned so that each joint's axis is the body's z
//! axis (as Featherstone's joint models are written): a joint's motion is then
//! a rotation about z or a translation along it, and its motion subspace picks
//! one component of a spatial vector instead of a product with the axis.

use crate::model::{JointKind, Model};
use crate::spatial::{Force, Inertia, Motion, Transform};
use nalgebra::{Matrix3, Vector3};

/// A joint's constants in its turned frames: from the parent body's turned
/// frame to this joint's turned frame at zero, and the body's inertia there.
#[derive(Debug, Clone)]
struct TurnedJoint {
    kind: JointKind,
    parent: Option<usize>,
    tree: Transform,
    inertia: Inertia,
}

/// Everything the algorithms compute, per joint, for the model it was made
/// from.
#[derive(Debug, Clone)]
pub struct Data {
    joints: Vec<TurnedJoint>,
    /// From the parent body's frame to joint i's body frame, at `transforms_q`
    /// (NaN until the first evaluation): evaluations at the same `q` share them.
    transforms: Vec<Transform>,
    transforms_q: Vec<f64>,
    /// Body velocities and accelerations, and their time derivatives.
    velocities: Vec<Motion>,
    accelerations: Vec<Motion>,
    acceleration_rates: Vec<Motion>,
    forces: Vec<Force>,
    force_rates: Vec<Force>,
    composites: Vec<Inertia>,
    /// The joint-space inertia matrix, row-major.
    mass_matrix: Vec<f64>,
    /// What [`forward_dynamics`] computed at `factored_q`, `factored_qdot`
    /// (NaN until the first call): `H + G`, the Cholesky factor of `M` and
    /// the inverses of its diagonal, and whether `M` is positive definite.
    /// Another torque at the same state needs only the solve.
    bias: Vec<f64>,
    factor: Vec<f64>,
    inverse_diagonal: Vec<f64>,
    positive_definite: bool,
    factored_q: Vec<f64>,
    factored_qdot: Vec<f64>,
}

/// A rotation whose third column is the unit `axis`: the coordinates of a
/// frame whose z axis is `axis`.
fn frame_along(axis: Vector3<f64>) -> Matrix3<f64> {
    let helper = if axis.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = (helper - axis * helper.dot(&axis)).normalize();
    Matrix3::from_columns(&[u, axis.cross(&u), axis])
}

impl Data {
    pub fn new(model: &Model) -> Self {
        let n = model.joints.len();
        let turns: Vec<Matrix3<f64>> = model.joints.iter().map(|j| frame_along(j.axis)).collect();
        let joints = model
            .joints
            .iter()
            .zip(&turns)
            .map(|(joint, turn)| {
                let parent_turn = joint.parent.map_or(Matrix3::identity(), |p| turns[p]);
                TurnedJoint {
                    kind: joint.kind,
                    parent: joint.parent,
                    tree: Transform {
                        rotation: turn.transpose() * joint.tree.rotation * parent_turn,
                        translation: parent_turn.tr_mul(&joint.tree.translation),
                    },
                    inertia: joint.inertia.back(&Transform {
                        rotation: *turn,
                        translation: Vector3::zeros(),
                    }),
                }
            })
            .collect();
        Data {
            joints,
            transforms: vec![Transform::identity(); n],
            transforms_q: vec![f64::NAN; n],
            velocities: vec![Motion::zero(); n],
            accelerations: vec![Motion::zero(); n],
            acceleration_rates: vec![Motion::zero(); n],
            forces: vec![Force::zero(); n],
            force_rates: vec![Force::zero(); n],
            composites: vec![Inertia::zero(); n],
            mass_matrix: vec![0.0; n * n],
            bias: vec![0.0; n],
            factor: vec![0.0; n * n],
            inverse_diagonal: vec![0.0; n],
            positive_definite: false,
            factored_q: vec![f64::NAN; n],
            factored_qdot: vec![f64::NAN; n],
        }
    }

    /// The mass matrix of the last [`crba`], row-major.
    pub fn mass_matrix(&self) -> &[f64] {
        &self.mass_matrix
    }
}

/// `x (k e_z)`, the cross product with `k` along z.
fn cross_z(x: &Vector3<f64>, k: f64) -> Vector3<f64> {
    Vector3::new(x.y * k, -x.x * k, 0.0)
}

/// The motion subspace `S` of a joint along z, and its products.
trait Subspace {
    /// `S rate` added to `m`.
    fn add_along(self, m: &mut Motion, rate: f64);
    /// `m x (S rate)`.
    fn crossed_by(self, m: &Motion, rate: f64) -> Motion;
    /// `(S rate) x* f`.
    fn cross_force(self, rate: f64, f: &Force) -> Force;
    /// `S . f`.
    fn power(self, f: &Force) -> f64;
    /// `I S`.
    fn momentum(self, inertia: &Inertia) -> Force;
}

impl Subspace for JointKind {
    fn add_along(self, m: &mut Motion, rate: f64) {
        match self {
            JointKind::Revolute => m.w.z += rate,
            JointKind::Prismatic => m.v.z += rate,
        }
    }

    fn crossed_by(self, m: &Motion, rate: f64) -> Motion {
        match self {
            JointKind::Revolute => Motion {
                w: cross_z(&m.w, rate),
                v: cross_z(&m.v, rate),
            },
            JointKind::Prismatic => Motion {
                w: Vector3::zeros(),
                v: cross_z(&m.w, rate),
            },
        }
    }

    fn cross_force(self, rate: f64, f: &Force) -> Force {
        match self {
            JointKind::Revolute => Force {
                n: -cross_z(&f.n, rate),
                f: -cross_z(&f.f, rate),
            },
            JointKind::Prismatic => Force {
                n: -cross_z(&f.f, rate),
                f: Vector3::zeros(),
            },
        }
    }

    fn power(self, f: &Force) -> f64 {
        match self {
            JointKind::Revolute => f.n.z,
            JointKind::Prismatic => f.f.z,
        }
    }

    fn momentum(self, inertia: &Inertia) -> Force {
        let h = inertia.first_moment;
        match self {
            JointKind::Revolute => Force {
                n: inertia.rotational.column(2).into_owned(),
                f: Vector3::new(-h.y, h.x, 0.0),
            },
            JointKind::Prismatic => Force {
                n: Vector3::new(h.y, -h.x, 0.0),
                f: Vector3::new(0.0, 0.0, inertia.mass),
            },
        }
    }
}

fn update_transforms(data: &mut Data, q: &[f64]) {
    if data.transforms_q == q {
        return;
    }
    data.transforms_q.copy_from_slice(q);
    for ((joint, transform), &q) in data.joints.iter().zip(&mut data.transforms).zip(q) {
        let tree = &joint.tree;
        *transform = match joint.kind {
            JointKind::Revolute => {
                let (s, c) = q.sin_cos();
                let e = &tree.rotation;
                let mut rotation = *e;
                for k in 0..3 {
                    rotation[(0, k)] = c * e[(0, k)] + s * e[(1, k)];
                    rotation[(1, k)] = c * e[(1, k)] - s * e[(0, k)];
                }
                Transform {
                    rotation,
                    translation: tree.translation,
                }
            }
            JointKind::Prismatic => Transform {
                rotation: tree.rotation,
                translation: tree.translation + tree.rotation.row(2).transpose() * q,
            },
        };
    }
}

/// Gravity as an upward acceleration of the base (so that no body needs a
/// gravity force of its own).
fn base_acceleration(model: &Model) -> Motion {
    Motion {
        w: Vector3::zeros(),
        v: -model.gravity,
    }
}

/// The joints' motion at one instant: positions, velocities, accelerations.
#[derive(Debug, Clone, Copy)]
pub struct JointMotion<'a> {
    pub q: &'a [f64],
    pub qdot: &'a [f64],
    pub qddot: &'a [f64],
}

/// The recursive Newton-Euler algorithm: the torques `tau = M q'' + H + G`
/// for `motion`, into `tau`.
pub fn rnea(model: &Model, data: &mut Data, motion: JointMotion, tau: &mut [f64]) {
    inverse_dynamics(model, data, motion, None, tau);
}

/// The rate of the inverse dynamics along `motion`, with the jerk term
/// removed: `F = d/dt [M q'' + H + G] - M q'''`, into `rate` (and the torques,
/// as [`rnea`] gives them, into `tau`).
pub fn inverse_dynamics_rate(
    model: &Model,
    data: &mut Data,
    motion: JointMotion,
    tau: &mut [f64],
    rate: &mut [f64],
) {
    inverse_dynamics(model, data, motion, Some(rate), tau);
}

/// RNEA, and where `rate` is given its time derivative with `q''' = 0`: each
/// body frame turns with its joint, so `d/dt (X_i m) = X_i m' - (S_i q'_i) x X_i m`
/// and `d/dt (X_i^T f) = X_i^T (f' + (S_i q'_i) x* f)`.
#[inline(always)]
fn inverse_dynamics(
    model: &Model,
    data: &mut Data,
    motion: JointMotion,
    mut rate: Option<&mut [f64]>,
    tau: &mut [f64],
) {
    debug_assert_eq!(model.joints.len(), data.joints.len());
    let JointMotion { q, qdot, qddot } = motion;
    update_transforms(data, q);
    let base = base_acceleration(model);
    for i in 0..data.joints.len() {
        let joint = &data.joints[i];
        let x = &data.transforms[i];
        let kind = joint.kind;
        let (mut v, carried_a) = match joint.parent {
            Some(p) => (
                x.motion(&data.velocities[p]),
                x.motion(&data.accelerations[p]),
            ),
            None => (Motion::zero(), x.motion(&base)),
        };
        kind.add_along(&mut v, qdot[i]);
        let mut a = carried_a + kind.crossed_by(&v, qdot[i]);
        kind.add_along(&mut a, qddot[i]);
        let inertia = &joint.inertia;
        let momentum = inertia.apply(&v);
        let force_of_a = inertia.apply(&a);
        data.forces[i] = force_of_a + v.cross_force(&momentum);
        if rate.is_some() {
            let carried_ad = joint
                .parent
                .map_or(Motion::zero(), |p| x.motion(&data.acceleration_rates[p]));
            let ad = carried_ad
                + kind.crossed_by(&carried_a, qdot[i])
                + kind.crossed_by(&a, qdot[i])
                + kind.crossed_by(&v, qddot[i]);
            data.acceleration_rates[i] = ad;
            data.force_rates[i] =
                inertia.apply(&ad) + a.cross_force(&momentum) + v.cross_force(&force_of_a);
        }
        data.velocities[i] = v;
        data.accelerations[i] = a;
    }
    for i in (0..data.joints.len()).rev() {
        let joint = &data.joints[i];
        let kind = joint.kind;
        tau[i] = kind.power(&data.forces[i]);
        if let Some(rate) = rate.as_deref_mut() {
            rate[i] = kind.power(&data.force_rates[i]);
        }
        if let Some(p) = joint.parent {
            let x = &data.transforms[i];
            let to_parent = x.force_back(&data.forces[i]);
            if rate.is_some() {
                let turning = kind.cross_force(qdot[i], &data.forces[i]);
                let rate_to_parent = x.force_back(&(data.force_rates[i] + turning));
                data.force_rates[p] += rate_to_parent;
            }
            data.forces[p] += to_parent;
        }
    }
}

/// The composite rigid body algorithm: the joint-space inertia matrix `M(q)`,
/// into [`Data::mass_matrix`].
pub fn crba(model: &Model, data: &mut Data, q: &[f64]) {
    debug_assert_eq!(model.joints.len(), data.joints.len());
    update_transforms(data, q);
    let n = data.joints.len();
    for (composite, joint) in data.composites.iter_mut().zip(&data.joints) {
        *composite = joint.inertia;
    }
    for i in (0..n).rev() {
        if let Some(p) = data.joints[i].parent {
            let carried = data.composites[i].back(&data.transforms[i]);
            data.composites[p] += carried;
        }
    }
    for i in 0..n {
        let kind = data.joints[i].kind;
        let mut force = kind.momentum(&data.composites[i]);
        data.mass_matrix[i * n + i] = kind.power(&force);
        let mut j = i;
        while let Some(p) = data.joints[j].parent {
            force = data.transforms[j].force_back(&force);
            j = p;
            let entry = data.joints[j].kind.power(&force);
            data.mass_matrix[i * n + j] = entry;
            data.mass_matrix[j * n + i] = entry;
        }
    }
}

/// Forward dynamics: `q'' = M^-1 (tau - H - G)`, into `qddot`, by [`crba`],
/// [`rnea`] with `q'' = 0` and a Cholesky factorization of `M`, which a call
/// at the same `q` and `q'` (another torque) reuses. `false` if `M` is not
/// positive definite at `q` (which a physical arm never gives).
pub fn forward_dynamics(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qdot: &[f64],
    tau: &[f64],
    qddot: &mut [f64],
) -> bool {
    let n = data.joints.len();
    if data.factored_q != q || data.factored_qdot != qdot {
        let mut bias = std::mem::take(&mut data.bias);
        qddot.fill(0.0);
        rnea(model, data, JointMotion { q, qdot, qddot }, &mut bias);
        data.bias = bias;
        crba(model, data, q);
        data.factor.copy_from_slice(&data.mass_matrix);
        data.positive_definite = cholesky_factor(&mut data.factor, n, &mut data.inverse_diagonal);
        data.factored_q.copy_from_slice(q);
        data.factored_qdot.copy_from_slice(qdot);
    }
    if !data.positive_definite {
        return false;
    }
    for i in 0..n {
        qddot[i] = tau[i] - data.bias[i];
    }
    cholesky_substitute(&data.factor, n, &data.inverse_diagonal, qddot);
    true
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(x, y)| x * y).sum::<f64>()
}

/// Overwrites the symmetric `A`, row-major `n` by `n`, by its Cholesky factor
/// `L` on and below the diagonal, and `inverse_diagonal` by `1 / L_jj`.
/// `false` if `A` is not positive definite.
fn cholesky_factor(a: &mut [f64], n: usize, inverse_diagonal: &mut [f64]) -> bool {
    for j in 0..n {
        let (above, below) = a.split_at_mut((j + 1) * n);
        let row_j = &above[j * n..];
        let pivot = row_j[j] - dot(&row_j[..j], &row_j[..j]);
        // A NaN pivot is refused too.
        if pivot.is_nan() || pivot <= 0.0 {
            return false;
        }
        let inverse = 1.0 / pivot.sqrt();
        inverse_diagonal[j] = inverse;
        for row_i in below.chunks_exact_mut(n) {
            row_i[j] = (row_i[j] - dot(&row_i[..j], &row_j[..j])) * inverse;
        }
    }
    true
}

/// Solves `L L^T x = b` with the factor of [`cholesky_factor`]; `b` is
/// overwritten by `x`.
fn cholesky_substitute(a: &[f64], n: usize, inverse_diagonal: &[f64], b: &mut [f64]) {
    for (i, row) in a.chunks_exact(n).enumerate() {
        b[i] = (b[i] - dot(&row[..i], &b[..i])) * inverse_diagonal[i];
    }
    for i in (0..n).rev() {
        let below: f64 = (i + 1..n).map(|k| a[k * n + i] * b[k]).sum();
        b[i] = (b[i] - below) * inverse_diagonal[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::urdf;

    /// A cart sliding along x and a pole hinged on it about y: a prismatic
    /// joint and a revolute one, neither along z.
    const CART_POLE: &str = r#"<robot name="cart_pole">
  <link name="rail"/>
  <link name="cart"><inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="pole"><inertial><origin xyz="0 0 0.4"/><mass value="0.5"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.003"/></inertial></link>
  <joint name="slide" type="prismatic"><parent link="rail"/><child link="cart"/><axis xyz="1 0 0"/></joint>
  <joint name="hinge" type="revolute"><parent link="cart"/><child link="pole"/><axis xyz="0 1 0"/></joint>
</robot>"#;

    const CART: f64 = 2.0;
    const POLE: f64 = 0.5;
    const LENGTH: f64 = 0.4;
    const POLE_INERTIA: f64 = 0.01;
    const G: f64 = 9.81;

    /// The cart-pole's Lagrangian dynamics: `M(q)` row-major and `M q'' + H + G`.
    fn lagrange(q: &[f64], qdot: &[f64], qddot: &[f64]) -> ([f64; 4], [f64; 2]) {
        let (s, c) = q[1].sin_cos();
        let coupling = POLE * LENGTH * c;
        let m = [
            CART + POLE,
            coupling,
            coupling,
            POLE * LENGTH * LENGTH + POLE_INERTIA,
        ];
        let tau = [
            m[0] * qddot[0] + m[1] * qddot[1] - POLE * LENGTH * s * qdot[1] * qdot[1],
            m[2] * qddot[0] + m[3] * qddot[1] - POLE * G * LENGTH * s,
        ];
        (m, tau)
    }

    #[test]
    fn a_prismatic_and_a_revolute_joint_off_z_follow_lagrange() {
        let robot = urdf::read_str(CART_POLE).unwrap();
        let joints = ["slide".to_string(), "hinge".to_string()];
        let model = Model::from_urdf(&robot, &joints, &Default::default()).unwrap();
        let mut data = Data::new(&model);
        let close = |what: &str, ours: &[f64], theirs: &[f64]| {
            for (a, b) in ours.iter().zip(theirs) {
                assert!(
                    (a - b).abs() <= 1e-12,
                    "{what}: {ours:?} against {theirs:?}"
                );
            }
        };
        for (q, qdot, qddot) in [
            ([0.3, 0.7], [1.1, -2.0], [0.5, 3.0]),
            ([-1.0, -2.5], [-0.4, 0.9], [-2.0, 1.0]),
        ] {
            let (m, tau) = lagrange(&q, &qdot, &qddot);
            crba(&model, &mut data, &q);
            close("M", data.mass_matrix(), &m);
            let mut ours = [0.0; 2];
            rnea(
                &model,
                &mut data,
                JointMotion {
                    q: &q,
                    qdot: &qdot,
                    qddot: &qddot,
                },
                &mut ours,
            );
            close("tau", &ours, &tau);
            let mut acceleration = [0.0; 2];
            assert!(forward_dynamics(
                &model,
                &mut data,
                &q,
                &qdot,
                &tau,
                &mut acceleration
            ));
            close("q''", &acceleration, &qddot);
            let (mut rate, mut with_rate) = ([0.0; 2], [0.0; 2]);
            let motion = JointMotion {
                q: &q,
                qdot: &qdot,
                qddot: &qddot,
            };
            inverse_dynamics_rate(&model, &mut data, motion, &mut with_rate, &mut rate);
            close("tau with the rate", &with_rate, &tau);
            // The derivative of tau along the motion with q''' = 0, centred.
            let dt = 1e-6;
            let along = |k: f64| {
                let q = [q[0] + k * dt * qdot[0], q[1] + k * dt * qdot[1]];
                let qdot = [qdot[0] + k * dt * qddot[0], qdot[1] + k * dt * qddot[1]];
                lagrange(&q, &qdot, &qddot).1
            };
            let (ahead, behind) = (along(1.0), along(-1.0));
            let centred = [
                (ahead[0] - behind[0]) / (2.0 * dt),
                (ahead[1] - behind[1]) / (2.0 * dt),
            ];
            for (a, b) in rate.iter().zip(&centred) {
                assert!((a - b).abs() <= 1e-6, "F: {rate:?} against {centred:?}");
            }
        }
    }
}
