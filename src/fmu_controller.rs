//! This product's FMU behind [`TrackingController`], so that the closed loop of
//! [`ftc_sim`] runs through the FMI calls a master makes: set the inputs,
//! `fmi2DoStep`, read `v` and its derivative.

use ftc_fmu::parameters::{self, Field, Value};
use ftc_fmu::variables::InputKind;
use ftc_law::{Measurement, Parameters};
use ftc_master::{Fmu, Slave};
use ftc_sim::{ControllerError, TorqueSegment, TrackingController};

pub struct FmuController<'s, 'fmu> {
    slave: &'s Slave<'fmu>,
    n: usize,
    /// The 8n vector inputs, then the n^2 entries of M_hat.
    input_references: Vec<u32>,
    inputs: Vec<f64>,
    v_references: Vec<u32>,
    /// `s[1..n]`, then `kappa`: read with one call.
    sliding_references: Vec<u32>,
    sliding_values: Vec<f64>,
    first_order: Vec<i32>,
    v_start: Vec<f64>,
    v_now: Vec<f64>,
    rate: Vec<f64>,
}

/// The number of joints a controller FMU was packaged for: its `q[i]` inputs.
pub fn joints(fmu: &Fmu) -> usize {
    fmu.input_len(InputKind::Position.name())
}

/// The value references of `M_hat[i,j]`, row by row.
pub fn m_hat_references(fmu: &Fmu, n: usize) -> Result<Vec<u32>, String> {
    (1..=n)
        .flat_map(|i| (1..=n).map(move |j| (i, j)))
        .map(|(i, j)| fmu.value_reference(&format!("M_hat[{i},{j}]")))
        .collect()
}

/// Sets every parameter of the controller FMU and `v_start`, and initializes
/// the instance at `t = 0`.
pub fn initialize(
    fmu: &Fmu,
    slave: &Slave,
    parameters: &Parameters,
    v_start: &[f64],
) -> Result<(), String> {
    let text = |e: ftc_master::CallError| e.to_string();
    slave.setup_experiment(0.0, None).map_err(text)?;
    slave.enter_initialization_mode().map_err(text)?;
    for field in Field::all() {
        let reference = fmu.value_reference(field.name())?;
        match parameters::get(parameters, field) {
            Value::Real(x) => slave.set_real(&[reference], &[x]),
            Value::Integer(i) => slave.set_integer(&[reference], &[i]),
        }
        .map_err(text)?;
    }
    slave
        .set_real(&fmu.element_references("v_start", v_start.len())?, v_start)
        .map_err(text)?;
    slave.exit_initialization_mode().map_err(text)?;
    Ok(())
}

impl<'s, 'fmu> FmuController<'s, 'fmu> {
    /// Sets the parameters and `v_start`, initializes the instance at `t = 0`.
    pub fn new(
        fmu: &'fmu Fmu,
        slave: &'s Slave<'fmu>,
        parameters: &Parameters,
        v_start: &[f64],
    ) -> Result<Self, String> {
        let n = joints(fmu);
        if v_start.len() != n {
            return Err(format!(
                "v_start has {} entries, the FMU {n} joints",
                v_start.len()
            ));
        }
        let mut input_references = Vec::with_capacity(8 * n + n * n);
        for kind in InputKind::MOTION.iter().chain(&[InputKind::FHat]) {
            input_references.extend(fmu.element_references(kind.name(), n)?);
        }
        input_references.extend(m_hat_references(fmu, n)?);
        initialize(fmu, slave, parameters, v_start)?;
        let v_references = fmu.element_references("v", n)?;
        let mut v_now = vec![0.0; n];
        slave
            .get_real(&v_references, &mut v_now)
            .map_err(|e| e.to_string())?;
        Ok(FmuController {
            slave,
            n,
            inputs: vec![0.0; input_references.len()],
            input_references,
            v_references,
            sliding_references: fmu
                .element_references("s", n)?
                .into_iter()
                .chain([fmu.value_reference("kappa")?])
                .collect(),
            sliding_values: vec![0.0; n + 1],
            first_order: vec![1; n],
            v_start: v_now.clone(),
            v_now,
            rate: vec![0.0; n],
        })
    }
}

impl TrackingController for FmuController<'_, '_> {
    fn dof(&self) -> usize {
        self.n
    }

    fn step(&mut self, m: &Measurement, h: f64) -> Result<TorqueSegment<'_>, ControllerError> {
        let n = self.n;
        let vectors = [
            m.q,
            m.qdot,
            m.qddot,
            m.q_d,
            m.q_d_dot,
            m.q_d_ddot,
            m.q_d_dddot,
            m.f_hat,
        ];
        for (k, vector) in vectors.iter().enumerate() {
            self.inputs[k * n..(k + 1) * n].copy_from_slice(vector);
        }
        let count = match m.m_hat {
            Some(m_hat) => {
                self.inputs[8 * n..].copy_from_slice(m_hat);
                self.inputs.len()
            }
            None => 8 * n,
        };
        let failed = |e: ftc_master::CallError| ControllerError(e.to_string());
        let slave = self.slave;
        slave
            .set_real(&self.input_references[..count], &self.inputs[..count])
            .map_err(failed)?;
        self.v_start.copy_from_slice(&self.v_now);
        slave.do_step(m.t, h).map_err(failed)?;
        slave
            .get_real(&self.v_references, &mut self.v_now)
            .map_err(failed)?;
        slave
            .get_real_output_derivatives(&self.v_references, &self.first_order, &mut self.rate)
            .map_err(failed)?;
        slave
            .get_real(&self.sliding_references, &mut self.sliding_values)
            .map_err(failed)?;
        Ok(TorqueSegment {
            start: &self.v_start,
            rate: &self.rate,
            end: &self.v_now,
        })
    }

    fn sliding_variable(&self) -> Option<&[f64]> {
        Some(&self.sliding_values[..self.n])
    }

    fn robust_gain(&self) -> Option<f64> {
        Some(self.sliding_values[self.n])
    }
}
