//! Controller + plant + reference, stepped at the communication step `h` with the
//! plant integrated by RK4 inside each step.

use super::plant::{Plant, STACK_DOF};
use super::reference::{Reference, ReferenceSample};
use ftc_law::{norm, AccelerationTiming, Measurement};
use rand::{rngs::StdRng, Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::fmt;

/// The torque a controller commands over one step: `v(t + tau) = start + tau * rate`
/// for `tau` in `[0, h]` (held at `start` under a zero-order hold), and the
/// torque it hands out at `t + h`: `start + h rate` for a law whose output is
/// the torque it reached. A static law has `rate = 0` and `end = start`.
#[derive(Debug, Clone, Copy)]
pub struct TorqueSegment<'a> {
    pub start: &'a [f64],
    pub rate: &'a [f64],
    pub end: &'a [f64],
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
#[serde(rename_all = "kebab-case")]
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
    /// Which torque the measured `q''` is taken under: the one acting from the
    /// communication point on, or the one the plant held at the end of the
    /// step that just ended (what an arm FMU in a Jacobi master reports).
    #[serde(default = "current_timing")]
    pub acceleration_timing: AccelerationTiming,
}

fn current_timing() -> AccelerationTiming {
    AccelerationTiming::Current
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeasurementNoise {
    /// rad
    pub position: f64,
    /// rad/s
    pub velocity: f64,
    pub seed: u64,
}

impl SimConfig {
    /// docs/law.md section 7: h = 1 ms, 6 s, q(0) = (0.3, -0.4), q'(0) = 0, v(0) = 0.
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
            acceleration_timing: AccelerationTiming::Current,
        }
    }
}

/// One communication point of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub e_norm: f64,
    pub kappa: Option<f64>,
    n: usize,
    /// `q, q', q_d, e, v`, then `s` where the law has one; `n` entries each,
    /// in one allocation (a run records one sample per step).
    values: Vec<f64>,
}

impl Sample {
    pub fn new(
        t: f64,
        q: &[f64],
        qdot: &[f64],
        q_d: &[f64],
        v: &[f64],
        s: Option<&[f64]>,
        kappa: Option<f64>,
    ) -> Self {
        let n = q.len();
        let mut values = Vec::with_capacity(6 * n);
        values.extend_from_slice(q);
        values.extend_from_slice(qdot);
        values.extend_from_slice(q_d);
        values.extend(q.iter().zip(q_d).map(|(a, b)| a - b));
        values.extend_from_slice(v);
        if let Some(s) = s {
            values.extend_from_slice(s);
        }
        Sample {
            t,
            e_norm: norm(&values[3 * n..4 * n]),
            kappa,
            n,
            values,
        }
    }

    fn block(&self, k: usize) -> &[f64] {
        &self.values[k * self.n..(k + 1) * self.n]
    }

    pub fn q(&self) -> &[f64] {
        self.block(0)
    }

    pub fn qdot(&self) -> &[f64] {
        self.block(1)
    }

    pub fn q_d(&self) -> &[f64] {
        self.block(2)
    }

    /// `e = q - q_d`.
    pub fn e(&self) -> &[f64] {
        self.block(3)
    }

    /// The torque at the start of the step (what a zero-order hold applies).
    pub fn v(&self) -> &[f64] {
        self.block(4)
    }

    /// The integral sliding variable, where the controller has one.
    pub fn s(&self) -> Option<&[f64]> {
        (self.values.len() == 6 * self.n).then(|| self.block(5))
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub samples: Vec<Sample>,
    /// What the controller (and the arm, where it is an FMU) logged during
    /// the run, in order, each line naming who logged it.
    pub log: Vec<String>,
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
    /// `integral of sum_i |v_i q'_i| dt`, J: the work the actuators do, counted
    /// whether they drive or brake.
    pub energy: f64,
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
        let mut energy = 0.0;
        for pair in self.samples.windows(2) {
            let power: f64 = pair[0]
                .v()
                .iter()
                .zip(pair[0].qdot())
                .map(|(v, qdot)| (v * qdot).abs())
                .sum();
            energy += power * (pair[1].t - pair[0].t);
            for (a, b) in pair[0].v().iter().zip(pair[1].v()) {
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
                .flat_map(|s| s.v().iter())
                .fold(0.0f64, |acc, v| acc.max(v.abs())),
            energy,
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

    /// The largest change of a joint's torque over one step that ends after
    /// `t`.
    pub fn largest_torque_step_after(&self, t: f64) -> f64 {
        self.samples
            .windows(2)
            .filter(|pair| pair[1].t > t + 1e-12)
            .flat_map(|pair| {
                pair[0]
                    .v()
                    .iter()
                    .zip(pair[1].v())
                    .map(|(a, b)| (b - a).abs())
            })
            .fold(0.0, f64::max)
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
    simulate_observed(controller, plant, nominal, reference, config, &mut |_| {})
}

/// As [`simulate_with_model`], calling `progress(t)` after every step (for a
/// progress bar).
pub fn simulate_observed(
    controller: &mut dyn TrackingController,
    plant: &dyn Plant,
    nominal: Option<&dyn Plant>,
    reference: &dyn Reference,
    config: &SimConfig,
    progress: &mut dyn FnMut(f64),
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
    // The torque the plant saw at the end of the last step.
    let mut v_held = config.v0.clone();
    let zeros = vec![0.0; n];
    let (mut qddot, mut q_measured, mut qdot_measured) = (zeros.clone(), q.clone(), qdot.clone());
    let (mut start, mut rate, mut f_hat) = (zeros.clone(), zeros.clone(), zeros.clone());
    let mut end = zeros.clone();
    let mut m_hat = nominal.map(|_| vec![0.0; n * n]);
    let mut r = ReferenceSample::zeros(n);
    let mut noise = StdRng::seed_from_u64(config.noise.seed);
    let mut add_noise = |x: &[f64], amplitude: f64, out: &mut [f64]| {
        for (o, v) in out.iter_mut().zip(x) {
            *o = if amplitude > 0.0 {
                v + amplitude * noise.random_range(-1.0..=1.0)
            } else {
                *v
            };
        }
    };
    let steps = match config.steps {
        StepSchedule::Fixed(h) => (config.duration / h).ceil() as usize + 1,
        StepSchedule::Variable { min, .. } => (config.duration / min).ceil() as usize + 1,
    };
    let mut samples = Vec::with_capacity(steps.min(10_000_000));
    while t < config.duration - 1e-12 {
        let h = match (&config.steps, rng.as_mut()) {
            (StepSchedule::Variable { min, max, .. }, Some(rng)) => rng.random_range(*min..=*max),
            (StepSchedule::Fixed(h), _) => *h,
            (StepSchedule::Variable { .. }, None) => {
                unreachable!("a variable schedule has a generator")
            }
        }
        .min(config.duration - t);
        // The loop hands the acceleration under the current torque unless
        // it stands in for a master that hands the previous one.
        let measured_under = match config.acceleration_timing {
            AccelerationTiming::PreviousTorque => &v_held,
            AccelerationTiming::Current | AccelerationTiming::Inferred => &v_now,
        };
        plant.acceleration_into(t, &q, &qdot, measured_under, &mut qddot);
        reference.sample_into(t, &mut r);
        if let (Some(model), Some(m_hat)) = (nominal, m_hat.as_mut()) {
            m_hat.copy_from_slice(model.inertia(&q).transpose().as_slice());
            f_hat.copy_from_slice(model.bias_rate(&q, &qdot, &qddot).total().as_slice());
        }
        add_noise(&q, config.noise.position, &mut q_measured);
        add_noise(&qdot, config.noise.velocity, &mut qdot_measured);
        let measurement = Measurement {
            t,
            q: &q_measured,
            qdot: &qdot_measured,
            qddot: &qddot,
            qddot_estimate: None,
            q_d: &r.q,
            q_d_dot: &r.qdot,
            q_d_ddot: &r.qddot,
            q_d_dddot: &r.qdddot,
            f_hat: &f_hat,
            m_hat: m_hat.as_deref(),
            torque_ramped: config.hold == Hold::FirstOrder,
        };
        let segment = controller.step(&measurement, h)?;
        start.copy_from_slice(segment.start);
        rate.copy_from_slice(segment.rate);
        end.copy_from_slice(segment.end);
        let held_rate = match config.hold {
            Hold::ZeroOrder => &zeros,
            Hold::FirstOrder => &rate,
        };
        samples.push(Sample::new(
            t,
            &q,
            &qdot,
            &r.q,
            &start,
            controller.sliding_variable(),
            controller.robust_gain(),
        ));
        // The measured q'' is the first stage's slope when the plant sees the
        // same torque it did at t.
        let known = (start == *measured_under).then_some(&qddot[..]);
        integrate(
            plant,
            t,
            h,
            config.substeps,
            &mut q,
            &mut qdot,
            &start,
            held_rate,
            known,
        );
        // The controller's torque at t + h, whatever the plant saw inside the step.
        v_now.copy_from_slice(&end);
        for ((v, s), r) in v_held.iter_mut().zip(&start).zip(held_rate) {
            *v = s + h * r;
        }
        if !(q.iter().chain(&qdot).all(|x| x.is_finite())) {
            return Err(ControllerError(format!(
                "the plant diverged at t = {t}: q = {q:?}"
            )));
        }
        t += h;
        progress(t);
    }
    samples.push(Sample::new(
        t,
        &q,
        &qdot,
        &reference.sample(t).q,
        &v_now,
        None,
        None,
    ));
    Ok(Trace {
        samples,
        log: Vec::new(),
    })
}

/// RK4 of `(q, q')` over `[t, t + h]` with `substeps` steps, the torque
/// `start + tau * rate` at `t + tau`. Allocation-free up to [`STACK_DOF`] joints.
/// `initial_acceleration` is `q''` at `(t, q, q')` under `start` when the
/// caller has it already (the first stage then reuses it).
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
    initial_acceleration: Option<&[f64]>,
) {
    let n = q.len();
    // x, k1 .. k4, the stage state, the stage torque: 6 blocks of 2n and one of n.
    let size = 13 * n;
    let mut on_stack = [0.0; 13 * STACK_DOF];
    let mut on_heap = Vec::new();
    let scratch: &mut [f64] = if n <= STACK_DOF {
        &mut on_stack[..size]
    } else {
        on_heap.resize(size, 0.0);
        &mut on_heap
    };
    let (x, rest) = scratch.split_at_mut(2 * n);
    let (slopes, rest) = rest.split_at_mut(8 * n);
    let (stage, torque) = rest.split_at_mut(2 * n);
    x[..n].copy_from_slice(q);
    x[n..].copy_from_slice(qdot);
    let dt = h / substeps as f64;
    for k in 0..substeps {
        let tau0 = k as f64 * dt;
        // Stage j is evaluated at tau0 + offset_j dt, at x + offset_j dt k_(j-1).
        for (j, offset) in [0.0, 0.5, 0.5, 1.0].into_iter().enumerate() {
            let (done, current) = slopes.split_at_mut(2 * n * j);
            let previous = done.get(done.len().saturating_sub(2 * n)..).unwrap_or(&[]);
            for (i, value) in stage.iter_mut().enumerate() {
                *value = x[i] + previous.get(i).map_or(0.0, |k| offset * dt * k);
            }
            let tau = tau0 + offset * dt;
            for ((v, s), r) in torque.iter_mut().zip(start).zip(rate) {
                *v = s + tau * r;
            }
            let slope = &mut current[..2 * n];
            let (stage_q, stage_qdot) = stage.split_at(n);
            slope[..n].copy_from_slice(stage_qdot);
            match initial_acceleration {
                Some(known) if k == 0 && j == 0 => slope[n..].copy_from_slice(known),
                _ => plant.acceleration_into(t + tau, stage_q, stage_qdot, torque, &mut slope[n..]),
            }
        }
        for i in 0..2 * n {
            let [k1, k2, k3, k4] = [0, 1, 2, 3].map(|j| slopes[2 * n * j + i]);
            x[i] += (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (dt / 6.0);
        }
    }
    q.copy_from_slice(&x[..n]);
    qdot.copy_from_slice(&x[n..]);
}
