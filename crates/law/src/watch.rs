//! Telling a loop that is about to diverge before it does.
//!
//! While the declared bounds hold, the law never lets the tracking error grow
//! far beyond where it started, and its robust gain stays within a few orders
//! of magnitude of its first value. A run that breaks either has lost the
//! sliding condition: the bounds are too small for the arm, the acceleration
//! is read at the wrong instant, or `rho` is so close to 1 that the gain
//! `1 / (1 - rho)` swamps the sampled loop.

use crate::StepReport;
use serde::{Deserialize, Serialize};
use std::fmt;

/// How far `||e||` may grow past `max(||e||, ERROR_FLOOR)` of the first
/// steps before a warning.
const ERROR_GROWTH: f64 = 10.0;
/// rad: an error this small at the start is not a scale to grow from.
const ERROR_FLOOR: f64 = 0.01;
/// How far `kappa` may grow past its largest value in the first steps before
/// a warning.
const GAIN_GROWTH: f64 = 1e4;
/// The steps whose largest `||e||` and `kappa` set the scales. More than one:
/// a master that starts its connections at 0 (fmpy's SSP runner) hands the
/// first step zeros for every input, so the first step alone sets no scale.
const FIRST_STEPS: u32 = 10;

/// What the watch saw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Symptom {
    ErrorGrew { from: f64, to: f64 },
    GainGrew { from: f64, to: f64 },
}

impl fmt::Display for Symptom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Symptom::ErrorGrew { from, to } => write!(
                f,
                "the tracking error ||e|| grew from {from:.3e} to {to:.3e} rad"
            ),
            Symptom::GainGrew { from, to } => {
                write!(f, "the robust gain kappa grew from {from:.3e} to {to:.3e}")
            }
        }?;
        write!(
            f,
            ": the loop is losing the sliding condition and may diverge. Likely causes: \
             declared bounds too small for this arm (lambda_min_invM, lambda_max_invM, c3, c4, \
             c5, alpha1_0, alpha1_1: sample them over the workspace and widen them), \
             acceleration_timing not matching the master (1 when the arm's qddot is from the \
             step that just ended, as in a Jacobi master), or rho near 1 (a badly conditioned \
             arm: supply a nominal M_hat with inertia_estimate = 1)"
        )
    }
}

/// Watches the steps of one run and reports the first symptom once.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DivergenceWatch {
    /// The steps observed, counted up to [`FIRST_STEPS`].
    steps: u32,
    /// The largest `(||e||, kappa)` of the first steps.
    first: (f64, f64),
    warned: bool,
}

impl DivergenceWatch {
    pub fn observe(&mut self, report: &StepReport) -> Option<Symptom> {
        let (e, kappa) = (report.e_norm, report.kappa);
        if self.steps < FIRST_STEPS {
            self.steps += 1;
            self.first = (self.first.0.max(e), self.first.1.max(kappa));
            return None;
        }
        if self.warned {
            return None;
        }
        let (first_e, first_kappa) = self.first;
        let error_scale = first_e.max(ERROR_FLOOR);
        let symptom = if e > ERROR_GROWTH * error_scale {
            Some(Symptom::ErrorGrew {
                from: first_e,
                to: e,
            })
        } else if first_kappa > 0.0 && kappa > GAIN_GROWTH * first_kappa {
            Some(Symptom::GainGrew {
                from: first_kappa,
                to: kappa,
            })
        } else {
            None
        };
        self.warned = symptom.is_some();
        symptom
    }
}
