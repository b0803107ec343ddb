//! A scenario as users couple it: the controller FMU and an arm FMU made from
//! the scenario's arm, stepped by the coupling master of `ftc-master`. The
//! reference (and, with a nominal model, `M_hat` and `F_hat` from the arm's
//! reported `q, q', q''`) is set on the controller before every step, as a
//! signal source would.

use crate::fmu_controller::{initialize, joints, m_hat_references};
use crate::scenario::Scenario;
use ftc_arm_fmu::PlantPackage;
use ftc_fmu::variables::InputKind;
use ftc_law::{InertiaEstimate, Parameters};
use ftc_master::{Component, Connection, Coupling, Fmu, Port, Slave, System};
use ftc_sim::reference::{Reference, ReferenceSample};
use ftc_sim::{Sample, StepSchedule, Trace};

/// The names the pair's components have in connections and SSP files.
pub const CONTROLLER: &str = "controller";
pub const ARM: &str = "arm";

/// The arm FMU's package for a scenario: its arm, initial state and sub-steps.
pub fn plant_package(scenario: &Scenario) -> PlantPackage {
    PlantPackage {
        arm: scenario.arm_definition.clone(),
        q_start: scenario.config.q0.clone(),
        qdot_start: scenario.config.qdot0.clone(),
        substeps: scenario.config.substeps,
    }
}

fn port(component: &str, base: &str, i: usize) -> Port {
    Port {
        component: component.into(),
        variable: format!("{base}[{i}]"),
    }
}

/// The pair's connections for `n` joints: the arm's `q, qdot, qddot` into the
/// controller, the controller's `v` into the arm.
pub fn pair_connections(n: usize) -> Vec<Connection> {
    let mut connections = Vec::with_capacity(4 * n);
    for i in 1..=n {
        for (output, input) in [("q", "q"), ("qdot", "qdot"), ("qddot", "qddot")] {
            connections.push(Connection {
                from: port(ARM, output, i),
                to: port(CONTROLLER, input, i),
            });
        }
        connections.push(Connection {
            from: port(CONTROLLER, "v", i),
            to: port(ARM, "v", i),
        });
    }
    connections
}

/// Reads `references` of `slave` into `values`.
fn read(slave: &Slave, references: &[u32], values: &mut [f64]) -> Result<(), String> {
    slave
        .get_real(references, values)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// The scenario run as the pair of FMUs under `coupling`, with the law's
/// `parameters` as given (`acceleration_timing` included). The arm holds each
/// torque over the step (zero-order hold).
pub fn through_pair(
    controller_fmu: &Fmu,
    arm_fmu: &Fmu,
    scenario: &Scenario,
    parameters: &Parameters,
    coupling: Coupling,
    progress: &mut dyn FnMut(f64),
) -> Result<Trace, String> {
    let n = scenario.dof();
    let h = match scenario.config.steps {
        StepSchedule::Fixed(h) => h,
        StepSchedule::Variable { .. } => {
            return Err(
                "a pair of FMUs runs on a fixed communication step; use master = \"in-process\" for a variable one"
                    .into(),
            )
        }
    };
    if scenario.config.noise.position > 0.0 || scenario.config.noise.velocity > 0.0 {
        return Err(
            "measurement noise is added by the in-process loop only; use master = \"in-process\""
                .into(),
        );
    }
    if joints(controller_fmu) != n || arm_fmu.input_len("v") != n {
        return Err(format!(
            "the scenario's arm has {n} joints; the controller FMU has {}, the arm FMU {}",
            joints(controller_fmu),
            arm_fmu.input_len("v")
        ));
    }
    let text = |e: ftc_master::CallError| e.to_string();
    let controller = controller_fmu
        .instantiate(CONTROLLER, false)
        .map_err(text)?;
    initialize(controller_fmu, &controller, parameters, &scenario.config.v0)?;
    let arm = arm_fmu.instantiate(ARM, false).map_err(text)?;
    arm.setup_experiment(0.0, None).map_err(text)?;
    arm.enter_initialization_mode().map_err(text)?;
    arm.exit_initialization_mode().map_err(text)?;

    let reference_inputs: Vec<u32> = [
        InputKind::DesiredPosition,
        InputKind::DesiredVelocity,
        InputKind::DesiredAcceleration,
        InputKind::DesiredJerk,
    ]
    .iter()
    .map(|kind| controller_fmu.element_references(kind.name(), n))
    .collect::<Result<Vec<_>, _>>()?
    .concat();
    let model_inputs: Vec<u32> = [
        controller_fmu.element_references(InputKind::FHat.name(), n)?,
        m_hat_references(controller_fmu, n)?,
    ]
    .concat();
    let arm_state: Vec<u32> = ["q", "qdot", "qddot"]
        .iter()
        .map(|base| arm_fmu.element_references(base, n))
        .collect::<Result<Vec<_>, _>>()?
        .concat();
    let torque = controller_fmu.element_references("v", n)?;
    let sliding: Vec<u32> = controller_fmu
        .element_references("s", n)?
        .into_iter()
        .chain([controller_fmu.value_reference("kappa")?])
        .collect();

    let mut system = System::new(
        vec![
            Component {
                name: CONTROLLER.into(),
                slave: controller,
            },
            Component {
                name: ARM.into(),
                slave: arm,
            },
        ],
        &pair_connections(n),
        coupling,
    )
    .map_err(|e| e.to_string())?;
    let nominal = scenario
        .nominal
        .as_ref()
        .filter(|_| parameters.inertia_estimate == InertiaEstimate::Model)
        .map(|model| model.plant());

    let steps = (scenario.config.duration / h).round() as usize;
    let mut samples = Vec::with_capacity(steps + 1);
    let mut r = ReferenceSample::zeros(n);
    let mut state = vec![0.0; 3 * n];
    let (mut v, mut s) = (vec![0.0; n], vec![0.0; n + 1]);
    let mut reference_values = vec![0.0; 4 * n];
    let mut model_values = vec![0.0; n + n * n];
    for k in 0..=steps {
        let t = k as f64 * h;
        let controller = system
            .component(CONTROLLER)
            .expect("the pair has a controller");
        let arm = system.component(ARM).expect("the pair has an arm");
        read(arm, &arm_state, &mut state)?;
        read(controller, &torque, &mut v)?;
        read(controller, &sliding, &mut s)?;
        scenario.trajectory.sample_into(t, &mut r);
        let (q, rest) = state.split_at(n);
        let (qdot, qddot) = rest.split_at(n);
        samples.push(Sample::new(t, q, qdot, &r.q, &v, Some(&s[..n]), Some(s[n])));
        if k == steps {
            break;
        }
        for (block, values) in reference_values
            .chunks_exact_mut(n)
            .zip([&r.q, &r.qdot, &r.qddot, &r.qdddot])
        {
            block.copy_from_slice(values);
        }
        controller
            .set_real(&reference_inputs, &reference_values)
            .map_err(text)?;
        if let Some(model) = nominal {
            let (f_hat, m_hat) = model_values.split_at_mut(n);
            f_hat.copy_from_slice(model.bias_rate(q, qdot, qddot).total().as_slice());
            m_hat.copy_from_slice(model.inertia(q).transpose().as_slice());
            controller
                .set_real(&model_inputs, &model_values)
                .map_err(text)?;
        }
        system.step(t, h).map_err(|e| format!("at t = {t}: {e}"))?;
        progress(t + h);
    }
    Ok(Trace { samples })
}
