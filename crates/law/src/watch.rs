//! Telling a loop that is about to diverge, or whose torque chatters, before
//! it fails.
//!
//! While the declared bounds hold, the law never lets the tracking error grow
//! far beyond where it started, its robust gain stays within a few orders of
//! magnitude of its first value, and its torque changes smoothly from step to
//! step. A run that breaks one of these has lost the sliding condition: the
//! bounds are too small for the arm, the acceleration is read at the wrong
//! instant, or `rho` is so close to 1 that the gain `1 / (1 - rho)` swamps the
//! sampled loop.

use crate::StepReport;
use serde::{Deserialize, Serialize};
use std::fmt;

/// How far `||e||` may grow past `max(||e||, ERROR_FLOOR)` of the first
/// steps before a warning.
const ERROR_GROWTH: f64 = 10.0;
/// rad: an error this small at the start is not a scale to grow from.
const ERROR_FLOOR: f64 = 0.01;
/// s after the start by which `||e||` is within `ERROR_GROWTH * ERROR_FLOOR`
/// for good: the law reaches the reference in finite time, well within this
/// on the arms it is built for, so a loop still that far off (a joint that
/// swings, or one lost after it settled) warns, however large its start.
const LATE: f64 = 2.0;
/// How far `kappa` may grow past its largest value in the first steps before
/// a warning.
const GAIN_GROWTH: f64 = 1e4;
/// The steps whose largest `||e||` and `kappa` set the scales. More than one:
/// a master that starts its connections at 0 (fmpy's SSP runner) hands the
/// first step zeros for every input, so the first step alone sets no scale.
const FIRST_STEPS: u32 = 10;
/// The torque chatters when, over a window of `CHATTER_WINDOW` steps, a
/// joint's torque travels (the sum of its changes' sizes) more than the
/// largest torque seen and more than `CHATTER_RATIO` times its net change. A
/// smooth torque travels little more than its net change, and in a window of
/// this length only a fraction of its size.
const CHATTER_WINDOW: u32 = 50;
const CHATTER_RATIO: f64 = 4.0;

/// What the watch saw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Symptom {
    ErrorGrew {
        from: f64,
        to: f64,
    },
    /// `||e||` was `error` at `after` s from the start, later than `LATE`.
    ErrorLate {
        error: f64,
        after: f64,
    },
    GainGrew {
        from: f64,
        to: f64,
    },
    /// In one window, joint `joint`'s torque travelled `travel` for a net
    /// change of `net`, while the torque reached `peak`.
    TorqueChatters {
        joint: usize,
        travel: f64,
        net: f64,
        peak: f64,
    },
}

impl fmt::Display for Symptom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Symptom::ErrorGrew { from, to } => write!(
                f,
                "the tracking error ||e|| grew from {from:.3e} to {to:.3e} rad"
            ),
            Symptom::ErrorLate { error, after } => write!(
                f,
                "the tracking error ||e|| is {error:.3e} rad {after:.3} s after the start"
            ),
            Symptom::GainGrew { from, to } => {
                write!(f, "the robust gain kappa grew from {from:.3e} to {to:.3e}")
            }
            Symptom::TorqueChatters {
                joint,
                travel,
                net,
                peak,
            } => write!(
                f,
                "the torque chatters: over the last {CHATTER_WINDOW} steps v[{}] went back and \
                 forth by {travel:.3e} in all for a net change of {net:.3e} (its largest value \
                 so far: {peak:.3e})",
                joint + 1
            ),
        }?;
        write!(
            f,
            ": the loop is losing the sliding condition and may diverge. Likely causes: \
             declared bounds too small for this arm (lambda_min_invM, lambda_max_invM, c3, c4, \
             c5, alpha1_0, alpha1_1: sample them over the workspace and widen them), \
             a declared acceleration_timing that does not match the master (leave it at 2, \
             inferred; acceleration_in_force says what each step took), or rho \
             near 1 (a badly conditioned arm: supply a nominal M_hat with \
             inertia_estimate = 1, or package its URDF in the FMU for inertia_estimate = 2)"
        )
    }
}

/// Watches the steps of one run and reports the first symptom once.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DivergenceWatch {
    /// The steps observed, counted up to [`FIRST_STEPS`].
    steps: u32,
    /// The largest `(||e||, kappa)` of the first steps.
    first: (f64, f64),
    /// s since the first step.
    elapsed: f64,
    /// The torque at the start of the last step and of the current window,
    /// each joint's travel in the window, and the largest `|v_i|` seen.
    torque: Vec<f64>,
    window_start: Vec<f64>,
    travel: Vec<f64>,
    window_steps: u32,
    peak: f64,
    warned: bool,
}

impl DivergenceWatch {
    /// A watch for `n` joints (it allocates here, not per step).
    pub fn new(n: usize) -> Self {
        DivergenceWatch {
            steps: 0,
            first: (0.0, 0.0),
            elapsed: 0.0,
            torque: vec![0.0; n],
            window_start: vec![0.0; n],
            travel: vec![0.0; n],
            window_steps: 0,
            peak: 0.0,
            warned: false,
        }
    }

    /// The number of joints it watches.
    pub fn dof(&self) -> usize {
        self.torque.len()
    }

    pub fn observe(&mut self, report: &StepReport) -> Option<Symptom> {
        let chatter = self.watch_torque(&report.v_start);
        let (e, kappa) = (report.e_norm, report.kappa);
        self.elapsed += report.h;
        if self.steps < FIRST_STEPS {
            self.steps += 1;
            self.first = (self.first.0.max(e), self.first.1.max(kappa));
            return None;
        }
        if self.warned {
            return None;
        }
        let (first_e, first_kappa) = self.first;
        let symptom = if e > ERROR_GROWTH * first_e.max(ERROR_FLOOR) {
            Some(Symptom::ErrorGrew {
                from: first_e,
                to: e,
            })
        } else if self.elapsed >= LATE && e > ERROR_GROWTH * ERROR_FLOOR {
            Some(Symptom::ErrorLate {
                error: e,
                after: self.elapsed,
            })
        } else if first_kappa > 0.0 && kappa > GAIN_GROWTH * first_kappa {
            Some(Symptom::GainGrew {
                from: first_kappa,
                to: kappa,
            })
        } else {
            chatter
        };
        self.warned = symptom.is_some();
        symptom
    }

    /// Follows the torque at the start of each step; the chattering symptom
    /// at the end of a window in which a joint's torque went back and forth.
    fn watch_torque(&mut self, torque: &[f64]) -> Option<Symptom> {
        if self.steps < FIRST_STEPS {
            // The steps that set the scales open no window either: after a
            // start of zeros the torque settles there by steps of several
            // times its size.
            self.torque.copy_from_slice(torque);
            self.window_start.copy_from_slice(torque);
            self.peak = torque.iter().fold(self.peak, |peak, v| peak.max(v.abs()));
            return None;
        }
        for ((v, before), travel) in torque.iter().zip(&mut self.torque).zip(&mut self.travel) {
            *travel += (v - *before).abs();
            *before = *v;
            self.peak = self.peak.max(v.abs());
        }
        self.window_steps += 1;
        if self.window_steps < CHATTER_WINDOW {
            return None;
        }
        let symptom = self
            .travel
            .iter()
            .zip(torque.iter().zip(&self.window_start))
            .enumerate()
            .find(|(_, (&travel, (v, start)))| {
                travel > self.peak && travel > CHATTER_RATIO * (*v - *start).abs()
            })
            .map(|(joint, (&travel, (v, start)))| Symptom::TorqueChatters {
                joint,
                travel,
                net: v - start,
                peak: self.peak,
            });
        self.window_start.copy_from_slice(torque);
        self.travel.fill(0.0);
        self.window_steps = 0;
        symptom
    }
}
