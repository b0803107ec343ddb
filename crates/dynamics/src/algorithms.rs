//! The algorithms of Featherstone's "Rigid Body Dynamics Algorithms" on a
//! [`Model`], in a [`Data`] that holds every intermediate quantity, so that
//! nothing is allocated after [`Data::new`].

use crate::model::{JointKind, Model};
use crate::spatial::{Force, Inertia, Motion, Transform};
use nalgebra::{DMatrix, DVectorViewMut, Vector3};

/// Everything the algorithms compute, per joint; one per model.
#[derive(Debug, Clone)]
pub struct Data {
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
    /// The joint-space inertia matrix, row-major, and the buffer its
    /// Cholesky factorization works in.
    mass_matrix: Vec<f64>,
    factor: DMatrix<f64>,
    scratch: Vec<f64>,
}

impl Data {
    pub fn new(model: &Model) -> Self {
        let n = model.joints.len();
        Data {
            transforms: vec![Transform::identity(); n],
            transforms_q: vec![f64::NAN; n],
            velocities: vec![Motion::zero(); n],
            accelerations: vec![Motion::zero(); n],
            acceleration_rates: vec![Motion::zero(); n],
            forces: vec![Force::zero(); n],
            force_rates: vec![Force::zero(); n],
            composites: vec![Inertia::zero(); n],
            mass_matrix: vec![0.0; n * n],
            factor: DMatrix::zeros(n, n),
            scratch: vec![0.0; n],
        }
    }

    /// The mass matrix of the last [`crba`], row-major.
    pub fn mass_matrix(&self) -> &[f64] {
        &self.mass_matrix
    }
}

/// The motion subspace of a one-degree-of-freedom joint, in its body's frame.
fn subspace(kind: JointKind, axis: Vector3<f64>) -> Motion {
    match kind {
        JointKind::Revolute => Motion {
            w: axis,
            v: Vector3::zeros(),
        },
        JointKind::Prismatic => Motion {
            w: Vector3::zeros(),
            v: axis,
        },
    }
}

fn update_transforms(model: &Model, data: &mut Data, q: &[f64]) {
    if data.transforms_q == q {
        return;
    }
    data.transforms_q.copy_from_slice(q);
    for (i, joint) in model.joints.iter().enumerate() {
        data.transforms[i] = joint.tree.then(&joint.motion_transform(q[i]));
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
fn inverse_dynamics(
    model: &Model,
    data: &mut Data,
    motion: JointMotion,
    mut rate: Option<&mut [f64]>,
    tau: &mut [f64],
) {
    let JointMotion { q, qdot, qddot } = motion;
    update_transforms(model, data, q);
    let base = base_acceleration(model);
    for (i, joint) in model.joints.iter().enumerate() {
        let x = data.transforms[i];
        let s = subspace(joint.kind, joint.axis);
        let joint_velocity = s.scaled(qdot[i]);
        let (parent_v, parent_a, parent_ad) = match joint.parent {
            Some(p) => (
                data.velocities[p],
                data.accelerations[p],
                data.acceleration_rates[p],
            ),
            None => (Motion::zero(), base, Motion::zero()),
        };
        let carried_v = x.motion(&parent_v);
        let carried_a = x.motion(&parent_a);
        let v = carried_v + joint_velocity;
        let a = carried_a + s.scaled(qddot[i]) + v.cross_motion(&joint_velocity);
        let inertia = &joint.inertia;
        let momentum = inertia.apply(&v);
        data.forces[i] = inertia.apply(&a) + v.cross_force(&momentum);
        if rate.is_some() {
            let joint_acceleration = s.scaled(qddot[i]);
            let ad = x.motion(&parent_ad) - joint_velocity.cross_motion(&carried_a)
                + a.cross_motion(&joint_velocity)
                + v.cross_motion(&joint_acceleration);
            data.acceleration_rates[i] = ad;
            data.force_rates[i] =
                inertia.apply(&ad) + a.cross_force(&momentum) + v.cross_force(&inertia.apply(&a));
        }
        data.velocities[i] = v;
        data.accelerations[i] = a;
    }
    for (i, joint) in model.joints.iter().enumerate().rev() {
        let s = subspace(joint.kind, joint.axis);
        tau[i] = s.dot(&data.forces[i]);
        if let Some(rate) = rate.as_deref_mut() {
            rate[i] = s.dot(&data.force_rates[i]);
        }
        if let Some(p) = joint.parent {
            let x = data.transforms[i];
            let to_parent = x.force_back(&data.forces[i]);
            if rate.is_some() {
                let turning = s.scaled(qdot[i]).cross_force(&data.forces[i]);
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
    update_transforms(model, data, q);
    let n = model.joints.len();
    for (i, joint) in model.joints.iter().enumerate() {
        data.composites[i] = joint.inertia;
    }
    for i in (0..n).rev() {
        if let Some(p) = model.joints[i].parent {
            let carried = data.composites[i].back(&data.transforms[i]);
            data.composites[p] += carried;
        }
    }
    data.mass_matrix.fill(0.0);
    for i in 0..n {
        let joint = &model.joints[i];
        let mut force = data.composites[i].apply(&subspace(joint.kind, joint.axis));
        data.mass_matrix[i * n + i] = subspace(joint.kind, joint.axis).dot(&force);
        let mut j = i;
        while let Some(p) = model.joints[j].parent {
            force = data.transforms[j].force_back(&force);
            j = p;
            let sj = subspace(model.joints[j].kind, model.joints[j].axis);
            let entry = sj.dot(&force);
            data.mass_matrix[i * n + j] = entry;
            data.mass_matrix[j * n + i] = entry;
        }
    }
}

/// Forward dynamics: `q'' = M^-1 (tau - H - G)`, into `qddot`, by [`crba`],
/// [`rnea`] with `q'' = 0` and a Cholesky factorization of `M`. `false` if `M`
/// is not positive definite at `q` (which a physical arm never gives).
pub fn forward_dynamics(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qdot: &[f64],
    tau: &[f64],
    qddot: &mut [f64],
) -> bool {
    let n = model.joints.len();
    let mut bias = std::mem::take(&mut data.scratch);
    qddot.fill(0.0);
    rnea(model, data, JointMotion { q, qdot, qddot }, &mut bias);
    crba(model, data, q);
    for i in 0..n {
        qddot[i] = tau[i] - bias[i];
    }
    data.scratch = bias;
    // M is symmetric: its row-major entries are its column-major ones.
    let mut matrix = std::mem::take(&mut data.factor);
    matrix.copy_from_slice(&data.mass_matrix);
    let Some(cholesky) = matrix.cholesky() else {
        data.factor = DMatrix::zeros(n, n);
        return false;
    };
    cholesky.solve_mut(&mut DVectorViewMut::from_slice(qddot, n));
    data.factor = cholesky.unpack();
    true
}
