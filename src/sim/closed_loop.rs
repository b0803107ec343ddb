//! Controller + plant + reference, stepped at the communication step `h` with the
//! plant integrated by RK4 inside each step.

use super::plant::Plant;
use super::reference::Reference;
use crate::law::{norm, Measurement};
use nalgebra::DVector;
use rand::{rngs::StdRng, Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::fmt;

/// The torque a controller commands over one step: `v(t + tau) = start + tau * rate`
/// for `tau` in `[0, h]`. A static law has `rate = 0`.
#[derive(Debug, Clone, Copy)]
pub struct TorqueSegment<'a> {
    pub start: &'a [f64],
    pub rate: &'a [f64],
}

/// A controller that can be closed around a plant: the law of this crate, a
/// baseline, or an FMU driven by the master.
pub trait TrackingController {
    fn dof(&self) -> usize;
    /// Reads the measurement at `t` and returns the torque over `[t, t + h]`.
    fn step(&mut self, m: &Measurement, h: f64) -> Result<TorqueSegment<'_>, ControllerError>;
    /// The integral sliding variable of the last step, where the law has one.
    fn sliding_variable(&self) -> Option<&[f64]> {
        None
    }
    /// The robust gain `kappa` of the last step, where the law has one.
    fn robust_gain(&self) -> Option<f64> {
        None
    }
}

/// A step a controller refused, with its reason.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerError(pub String);

impl fmt::Display for ControllerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ControllerError {}

/// How the plant sees the torque inside a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Hold {
    /// `v` held at its value at the start of the step.
    ZeroOrder,
    /// `v` ramped with the commanded rate `v'` (exact for the law's piecewise-linear `v`).
    FirstOrder,
}

/// The communication steps of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum StepSchedule {
    Fixed(f64),
    /// Steps drawn uniformly from `[min, max]`, reproducible from `seed`.
    Variable {
        min: f64,
        max: f64,
        seed: u64,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    pub steps: StepSchedule,
    pub duration: f64,
    /// RK4 sub-steps of the plant inside one communication step.
    pub substeps: usize,
    pub hold: Hold,
    pub q0: Vec<f64>,
    pub qdot0: Vec<f64>,
    /// The torque acting on the plant before the first step (it sets the first
    /// measured acceleration).
    pub v0: Vec<f64>,
    /// Uniform noise added to the measured `q` and `q'` (the plant is unaffected).
    pub noise: MeasurementNoise,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MeasurementNoise {
    /// rad
    pub position: f64,
    /// rad/s
    pub velocity: f64,
    pub seed: u64,
}

impl SimConfig {
    /// controller.md section 7: h = 1 ms, 6 s, q(0) = (0.3, -0.4), q'(0) = 0, v(0) = 0.
    pub fn section7(hold: Hold) -> Self {
        SimConfig {
            steps: StepSchedule::Fixed(1e-3),
            duration: 6.0,
            substeps: 10,
            hold,
            q0: vec![0.3, -0.4],
            qdot0: vec![0.0, 0.0],
            v0: vec![0.0, 0.0],
            noise: MeasurementNoise::default(),
        }
    }
}

/// One communication point of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub q: Vec<f64>,
    pub q_d: Vec<f64>,
    pub e: Vec<f64>,
    pub e_norm: f64,
    /// The torque at the start of the step (what a zero-order hold applies).
    pub v: Vec<f64>,
    pub s: Option<Vec<f64>>,
    pub kappa: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub samples: Vec<Sample>,
}

/// The figures the issues and the README quote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// `(threshold, time)`: after `time`, `||e||` stays at or below `threshold`
    /// to the end of the run; `None` if it does not end below it.
    pub settling: Vec<(f64, Option<f64>)>,
    pub final_error: f64,
    pub peak_error: f64,
    pub max_torque_step: f64,
    /// `sum over steps and joints of |v_i(t_k+1) - v_i(t_k)|`.
    pub total_variation: f64,
    pub peak_torque: f64,
}

pub const SETTLING_THRESHOLDS: [f64; 5] = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6];

impl Trace {
    pub fn summary(&self) -> Summary {
        let last = self
            .samples
            .last()
            .expect("a trace has at least one sample");
        let settling = SETTLING_THRESHOLDS
            .iter()
            .map(|&threshold| (threshold, self.settling_time(threshold)))
            .collect();
        let mut max_torque_step = 0.0f64;
        let mut total_variation = 0.0;
        for pair in self.samples.windows(2) {
            for (a, b) in pair[0].v.iter().zip(&pair[1].v) {
                max_torque_step = max_torque_step.max((b - a).abs());
                total_variation += (b - a).abs();
            }
        }
        Summary {
            settling,
            final_error: last.e_norm,
            peak_error: self.samples.iter().map(|s| s.e_norm).fold(0.0, f64::max),
            max_torque_step,
            total_variation,
            peak_torque: self
                .samples
                .iter()
                .flat_map(|s| s.v.iter())
                .fold(0.0f64, |acc, v| acc.max(v.abs())),
        }
    }

    /// The time from which `||e|| <= threshold` holds to the end of the run.
    pub fn settling_time(&self, threshold: f64) -> Option<f64> {
        match self.samples.iter().rposition(|s| s.e_norm > threshold) {
            None => Some(self.samples[0].t),
            Some(i) if i + 1 < self.samples.len() => Some(self.samples[i + 1].t),
            Some(_) => None,
        }
    }

    /// The largest `||e||` at or after `t`.
    pub fn max_error_after(&self, t: f64) -> f64 {
        self.samples
            .iter()
            .filter(|s| s.t >= t - 1e-12)
            .map(|s| s.e_norm)
            .fold(0.0, f64::max)
    }
}

/// Runs the closed loop. The controller measures `q''` as the plant's
/// acceleration under the torque acting at that instant.
pub fn simulate(
    controller: &mut dyn TrackingController,
    plant: &dyn Plant,
    reference: &dyn Reference,
    config: &SimConfig,
) -> Result<Trace, ControllerError> {
    simulate_with_model(controller, plant, None, reference, config)
}

/// As [`simulate`], with a model of the arm (which may differ from `plant`)
/// supplying the inputs `M_hat = M_nominal(q)` and `F_hat = F_nominal(q, q', q'')`
/// of the dynamic computed torque (6).
pub fn simulate_with_model(
    controller: &mut dyn TrackingController,
    plant: &dyn Plant,
    nominal: Option<&dyn Plant>,
    reference: &dyn Reference,
    config: &SimConfig,
) -> Result<Trace, ControllerError> {
    let n = plant.dof();
    assert_eq!(controller.dof(), n, "controller and plant differ in joints");
    assert_eq!(reference.dof(), n, "reference and plant differ in joints");
    let mut rng = match config.steps {
        StepSchedule::Variable { seed, .. } => Some(StdRng::seed_from_u64(seed)),
        StepSchedule::Fixed(_) => None,
    };
    let mut t = 0.0;
    let mut q = config.q0.clone();
    let mut qdot = config.qdot0.clone();
    let mut v_now = config.v0.clone();
    let zeros = vec![0.0; n];
    let mut noise = StdRng::seed_from_u64(config.noise.seed);
    let mut noisy = |x: &[f64], amplitude: f64| -> Vec<f64> {
        x.iter()
            .map(|v| {
                if amplitude > 0.0 {
                    v + amplitude * noise.random_range(-1.0..=1.0)
                } else {
                    *v
                }
            })
            .collect()
    };
    let mut samples = Vec::new();
    while t < config.duration - 1e-12 {
        let h = match (&config.steps, rng.as_mut()) {
            (StepSchedule::Variable { min, max, .. }, Some(rng)) => rng.random_range(*min..=*max),
            (StepSchedule::Fixed(h), _) => *h,
            (StepSchedule::Variable { .. }, None) => {
                unreachable!("a variable schedule has a generator")
            }
        }
        .min(config.duration - t);
        let qddot = plant.acceleration(t, &q, &qdot, &v_now);
        let r = reference.sample(t);
        let m_hat = nominal.map(|model| model.inertia(&q).transpose().as_slice().to_vec());
        let f_hat = nominal.map_or_else(
            || zeros.clone(),
            |model| {
                model
                    .bias_rate(&q, &qdot, qddot.as_slice())
                    .total()
                    .as_slice()
                    .to_vec()
            },
        );
        let (q_measured, qdot_measured) = (
            noisy(&q, config.noise.position),
            noisy(&qdot, config.noise.velocity),
        );
        let measurement = Measurement {
            t,
            q: &q_measured,
            qdot: &qdot_measured,
            qddot: qddot.as_slice(),
            q_d: &r.q,
            q_d_dot: &r.qdot,
            q_d_ddot: &r.qddot,
            q_d_dddot: &r.qdddot,
            f_hat: &f_hat,
            m_hat: m_hat.as_deref(),
        };
        let segment = controller.step(&measurement, h)?;
        let start = segment.start.to_vec();
        let rate = segment.rate.to_vec();
        let held_rate = match config.hold {
            Hold::ZeroOrder => &zeros,
            Hold::FirstOrder => &rate,
        };
        let e: Vec<f64> = q.iter().zip(&r.q).map(|(a, b)| a - b).collect();
        samples.push(Sample {
            t,
            e_norm: norm(&e),
            e,
            q: q.clone(),
            q_d: r.q,
            v: start.clone(),
            s: controller.sliding_variable().map(<[f64]>::to_vec),
            kappa: controller.robust_gain(),
        });
        integrate(
            plant,
            t,
            h,
            config.substeps,
            &mut q,
            &mut qdot,
            &start,
            held_rate,
        );
        // The controller's torque at t + h, whatever the plant saw inside the step.
        v_now = start.iter().zip(&rate).map(|(v, r)| v + h * r).collect();
        if !(q.iter().chain(&qdot).all(|x| x.is_finite())) {
            return Err(ControllerError(format!(
                "the plant diverged at t = {t}: q = {q:?}"
            )));
        }
        t += h;
    }
    let r = reference.sample(t);
    let e: Vec<f64> = q.iter().zip(&r.q).map(|(a, b)| a - b).collect();
    samples.push(Sample {
        t,
        e_norm: norm(&e),
        e,
        q,
        q_d: r.q,
        v: v_now,
        s: None,
        kappa: None,
    });
    Ok(Trace { samples })
}

/// RK4 of `(q, q')` over `[t, t + h]` with `substeps` steps, the torque
/// `start + tau * rate` at `t + tau`.
#[allow(clippy::too_many_arguments)]
pub fn integrate(
    plant: &dyn Plant,
    t: f64,
    h: f64,
    substeps: usize,
    q: &mut [f64],
    qdot: &mut [f64],
    start: &[f64],
    rate: &[f64],
) {
    let n = q.len();
    let dt = h / substeps as f64;
    let derivative = |tau: f64, x: &DVector<f64>| -> DVector<f64> {
        let v: Vec<f64> = start.iter().zip(rate).map(|(s, r)| s + tau * r).collect();
        let acceleration = plant.acceleration(t + tau, &x.as_slice()[..n], &x.as_slice()[n..], &v);
        let mut dx = DVector::zeros(2 * n);
        dx.rows_mut(0, n).copy_from(&x.rows(n, n));
        dx.rows_mut(n, n).copy_from(&acceleration);
        dx
    };
    let mut x = DVector::from_iterator(2 * n, q.iter().chain(qdot.iter()).copied());
    for k in 0..substeps {
        let tau = k as f64 * dt;
        let k1 = derivative(tau, &x);
        let k2 = derivative(tau + dt / 2.0, &(&x + &k1 * (dt / 2.0)));
        let k3 = derivative(tau + dt / 2.0, &(&x + &k2 * (dt / 2.0)));
        let k4 = derivative(tau + dt, &(&x + &k3 * dt));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
    }
    q.copy_from_slice(&x.as_slice()[..n]);
    qdot.copy_from_slice(&x.as_slice()[n..]);
}
