//! This product's FMU behind [`TrackingController`], so that the closed loop of
//! [`ftc_sim`] runs through the FMI calls a master makes: set the inputs, do
//! the step, read `v` and its derivative. Either version of the standard:
//! an FMI 2.0 instance names each element, an FMI 3.0 instance each array,
//! and the values are laid out the same way.

use ftc_fmu::parameters::{self, Field, Value};
use ftc_fmu::variables::InputKind;
use ftc_law::{Measurement, Parameters};
use ftc_master::fmi3::{Fmu3, Slave3};
use ftc_master::{CallError, Fmu, Slave};
use ftc_sim::{ControllerError, TorqueSegment, TrackingController};

/// The calls of initialization and of one step, as an instance of either
/// version makes them.
pub trait ControllerInstance {
    fn set_real(&self, references: &[u32], values: &[f64]) -> Result<(), CallError>;
    fn set_integer(&self, references: &[u32], values: &[i32]) -> Result<(), CallError>;
    fn get_real(&self, references: &[u32], values: &mut [f64]) -> Result<(), CallError>;
    fn get_rate(
        &self,
        references: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), CallError>;
    fn do_step(&self, t: f64, h: f64) -> Result<(), CallError>;
}

impl ControllerInstance for Slave<'_> {
    fn set_real(&self, references: &[u32], values: &[f64]) -> Result<(), CallError> {
        Slave::set_real(self, references, values).map(drop)
    }
    fn set_integer(&self, references: &[u32], values: &[i32]) -> Result<(), CallError> {
        Slave::set_integer(self, references, values).map(drop)
    }
    fn get_real(&self, references: &[u32], values: &mut [f64]) -> Result<(), CallError> {
        Slave::get_real(self, references, values).map(drop)
    }
    fn get_rate(
        &self,
        references: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), CallError> {
        self.get_real_output_derivatives(references, orders, values)
            .map(drop)
    }
    fn do_step(&self, t: f64, h: f64) -> Result<(), CallError> {
        Slave::do_step(self, t, h).map(drop)
    }
}

impl ControllerInstance for Slave3<'_> {
    fn set_real(&self, references: &[u32], values: &[f64]) -> Result<(), CallError> {
        self.set_float64(references, values).map(drop)
    }
    fn set_integer(&self, references: &[u32], values: &[i32]) -> Result<(), CallError> {
        self.set_int32(references, values).map(drop)
    }
    fn get_real(&self, references: &[u32], values: &mut [f64]) -> Result<(), CallError> {
        self.get_float64(references, values).map(drop)
    }
    fn get_rate(
        &self,
        references: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<(), CallError> {
        self.get_output_derivatives(references, orders, values)
            .map(drop)
    }
    fn do_step(&self, t: f64, h: f64) -> Result<(), CallError> {
        Slave3::do_step(self, t, h).map(drop)
    }
}

/// The value references a step uses, for one version's variables.
struct Wiring {
    /// The 8 vector inputs (their elements, or the arrays), without and with `M_hat`.
    inputs: Vec<u32>,
    inputs_with_m_hat: Vec<u32>,
    v: Vec<u32>,
    /// One derivative order (1) per reference of `v`.
    first_order: Vec<i32>,
    /// `s[1..n]`, then `kappa`: read with one call.
    sliding: Vec<u32>,
}

pub struct FmuController<'s, S: ControllerInstance> {
    slave: &'s S,
    n: usize,
    wiring: Wiring,
    /// The 8n vector inputs, then the n^2 entries of M_hat.
    inputs: Vec<f64>,
    sliding_values: Vec<f64>,
    v_start: Vec<f64>,
    v_now: Vec<f64>,
    rate: Vec<f64>,
}

/// The number of joints a controller FMU was packaged for: its `q[i]` inputs.
pub fn joints(fmu: &Fmu) -> usize {
    fmu.input_len(InputKind::Position.name())
}

/// The names of `M_hat[i,j]`, row by row.
pub fn m_hat_names(n: usize) -> impl Iterator<Item = String> {
    (1..=n).flat_map(move |i| (1..=n).map(move |j| format!("M_hat[{i},{j}]")))
}

fn text(e: CallError) -> String {
    e.to_string()
}

/// Sets every parameter of the law on `slave`, its variables found by name.
fn set_parameters(
    slave: &impl ControllerInstance,
    reference: impl Fn(&str) -> Result<u32, String>,
    parameters: &Parameters,
) -> Result<(), String> {
    for field in Field::all() {
        let reference = [reference(field.name())?];
        match parameters::get(parameters, field) {
            Value::Real(x) => slave.set_real(&reference, &[x]),
            Value::Integer(i) => slave.set_integer(&reference, &[i]),
        }
        .map_err(text)?;
    }
    Ok(())
}

/// Sets every parameter of the FMI 2.0 controller FMU and `v_start`, and
/// initializes the instance at `t = 0`.
pub fn initialize(
    fmu: &Fmu,
    slave: &Slave,
    parameters: &Parameters,
    v_start: &[f64],
) -> Result<(), String> {
    slave.setup_experiment(0.0, None).map_err(text)?;
    slave.enter_initialization_mode().map_err(text)?;
    set_parameters(slave, |name| fmu.value_reference(name), parameters)?;
    slave
        .set_real(&fmu.element_references("v_start", v_start.len())?, v_start)
        .map_err(text)?;
    slave.exit_initialization_mode().map_err(text)?;
    Ok(())
}

/// Sets `n` in Configuration Mode, then every parameter and `v_start`, and
/// initializes the FMI 3.0 instance at `t = 0`.
pub fn initialize3(
    fmu: &Fmu3,
    slave: &Slave3,
    parameters: &Parameters,
    v_start: &[f64],
) -> Result<(), String> {
    slave.enter_configuration_mode().map_err(text)?;
    slave
        .set_uint64(&[fmu.value_reference("n")?], &[v_start.len() as u64])
        .map_err(text)?;
    slave.exit_configuration_mode().map_err(text)?;
    slave.enter_initialization_mode(0.0).map_err(text)?;
    set_parameters(slave, |name| fmu.value_reference(name), parameters)?;
    slave
        .set_float64(&[fmu.value_reference("v_start")?], v_start)
        .map_err(text)?;
    slave.exit_initialization_mode().map_err(text)?;
    Ok(())
}

impl<'s, 'fmu> FmuController<'s, Slave<'fmu>> {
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
        let mut inputs = Vec::with_capacity(8 * n + n * n);
        for kind in InputKind::MOTION.iter().chain(&[InputKind::FHat]) {
            inputs.extend(fmu.element_references(kind.name(), n)?);
        }
        let mut inputs_with_m_hat = inputs.clone();
        for name in m_hat_names(n) {
            inputs_with_m_hat.push(fmu.value_reference(&name)?);
        }
        let wiring = Wiring {
            inputs,
            inputs_with_m_hat,
            v: fmu.element_references("v", n)?,
            first_order: vec![1; n],
            sliding: fmu
                .element_references("s", n)?
                .into_iter()
                .chain([fmu.value_reference("kappa")?])
                .collect(),
        };
        initialize(fmu, slave, parameters, v_start)?;
        FmuController::started(slave, n, wiring)
    }
}

impl<'s, 'fmu> FmuController<'s, Slave3<'fmu>> {
    /// Sets `n` to the number of entries of `v_start` in Configuration Mode,
    /// the parameters and `v_start`, and initializes the instance at `t = 0`.
    pub fn new3(
        fmu: &'fmu Fmu3,
        slave: &'s Slave3<'fmu>,
        parameters: &Parameters,
        v_start: &[f64],
    ) -> Result<Self, String> {
        let reference = |kind: InputKind| fmu.value_reference(kind.name());
        let inputs = InputKind::MOTION
            .iter()
            .chain(&[InputKind::FHat])
            .map(|&kind| reference(kind))
            .collect::<Result<Vec<u32>, String>>()?;
        let mut inputs_with_m_hat = inputs.clone();
        inputs_with_m_hat.push(reference(InputKind::MHat)?);
        let wiring = Wiring {
            inputs,
            inputs_with_m_hat,
            v: vec![fmu.value_reference("v")?],
            first_order: vec![1],
            sliding: vec![fmu.value_reference("s")?, fmu.value_reference("kappa")?],
        };
        initialize3(fmu, slave, parameters, v_start)?;
        FmuController::started(slave, v_start.len(), wiring)
    }
}

impl<'s, S: ControllerInstance> FmuController<'s, S> {
    fn started(slave: &'s S, n: usize, wiring: Wiring) -> Result<Self, String> {
        let mut v_now = vec![0.0; n];
        slave.get_real(&wiring.v, &mut v_now).map_err(text)?;
        Ok(FmuController {
            slave,
            n,
            wiring,
            inputs: vec![0.0; 8 * n + n * n],
            sliding_values: vec![0.0; n + 1],
            v_start: v_now.clone(),
            v_now,
            rate: vec![0.0; n],
        })
    }
}

impl<S: ControllerInstance> TrackingController for FmuController<'_, S> {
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
        let (references, count) = match m.m_hat {
            Some(m_hat) => {
                self.inputs[8 * n..].copy_from_slice(m_hat);
                (&self.wiring.inputs_with_m_hat, self.inputs.len())
            }
            None => (&self.wiring.inputs, 8 * n),
        };
        let failed = |e: CallError| ControllerError(e.to_string());
        let slave = self.slave;
        slave
            .set_real(references, &self.inputs[..count])
            .map_err(failed)?;
        self.v_start.copy_from_slice(&self.v_now);
        slave.do_step(m.t, h).map_err(failed)?;
        slave
            .get_real(&self.wiring.v, &mut self.v_now)
            .map_err(failed)?;
        if m.torque_ramped {
            slave
                .get_rate(&self.wiring.v, &self.wiring.first_order, &mut self.rate)
                .map_err(failed)?;
        }
        slave
            .get_real(&self.wiring.sliding, &mut self.sliding_values)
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
