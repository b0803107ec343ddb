//! The predictive rule cancels the equivalent disturbance over however many
//! steps the implicit rule reaches `s = 0` (docs/law.md section 10).

mod common;

use ftc_law::{
    AccelerationSource, AccelerationTiming, Controller, Discretization, InertiaEstimate,
    Parameters, TorqueOutput,
};

/// `max ||s||` over [1, 2] s on an arm of constant inertia `diag(1, 2)`,
/// its nominal `M_hat` 10 % heavy, under a disturbance torque growing
/// linearly in time (so a constant `w`), tracking sines; `q''` is handed
/// under the torque acting from now on.
fn late_sliding_variable(discretization: Discretization, reaching_steps: f64) -> f64 {
    let inverse = [1.0, 0.5];
    let m_hat = [1.1, 0.0, 0.0, 2.2];
    let mut parameters = Parameters {
        inertia_estimate: InertiaEstimate::Model,
        rho_model: 0.2,
        acceleration_timing: AccelerationTiming::Current,
        discretization,
        torque_output: TorqueOutput::Reached,
        reaching_steps,
        ..Parameters::default()
    };
    parameters.estimation.acceleration = AccelerationSource::Input;
    let mut controller = Controller::new(&parameters, &[0.0, 0.0]).unwrap();
    let h = 1e-3;
    let (mut q, mut qdot) = ([0.0; 2], [0.5, 0.6]);
    let mut late = 0.0f64;
    for k in 0..2000 {
        let t = k as f64 * h;
        let torque = controller.torque().to_vec();
        let accel = |t: f64| {
            let grown = 1.0 + t;
            [
                inverse[0] * (torque[0] - 2.0 * grown),
                inverse[1] * (torque[1] + 1.5 * grown),
            ]
        };
        common::step_on_two_sines(&mut controller, t, [&q, &qdot, &accel(t)], &m_hat, h);
        if t >= 1.0 {
            late = late.max(controller.report().s_norm);
        }
        // The torque is held over the step; the disturbance grows in it.
        let (start, end) = (accel(t), accel(t + h));
        for i in 0..2 {
            q[i] += h * qdot[i] + h * h / 6.0 * (2.0 * start[i] + end[i]);
            qdot[i] += h / 2.0 * (start[i] + end[i]);
        }
    }
    late
}

#[test]
fn the_predictive_rule_cancels_the_disturbance_over_several_reaching_steps() {
    for reaching_steps in [1.0, 3.0] {
        let implicit = late_sliding_variable(Discretization::Implicit, reaching_steps);
        let predictive = late_sliding_variable(Discretization::Predictive, reaching_steps);
        assert!(
            predictive < implicit / 10.0,
            "reaching over {reaching_steps} steps: max ||s|| on [1, 2] s {predictive:.3e} \
             with the predictive rule against {implicit:.3e} with the implicit one"
        );
    }
}
