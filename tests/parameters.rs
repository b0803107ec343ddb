//! Every parameter rule refuses a violating value with a message naming the
//! parameter, the value and the rule.

use ftc_fmu::parameters::{self, Field, Value};
use ftc_law::{Controller, Parameter, Parameters};

fn refused(mut change: impl FnMut(&mut Parameters)) -> String {
    let mut parameters = Parameters::default();
    change(&mut parameters);
    let error = parameters
        .check()
        .expect_err("the parameters should be refused");
    let via_constructor =
        Controller::new(&parameters, &[0.0, 0.0]).expect_err("refused at construction too");
    assert_eq!(error.to_string(), via_constructor.to_string());
    error.to_string()
}

fn set_refused(field: Field, value: Value) -> String {
    let mut parameters = Parameters::default();
    let before = parameters.clone();
    let message = parameters::set(&mut parameters, field, value)
        .expect_err("the value should be refused")
        .to_string();
    assert_eq!(
        parameters, before,
        "a refused set leaves the parameters as they were"
    );
    message
}

#[test]
fn defaults_are_valid() {
    Parameters::default().check().unwrap();
    let p = Parameters::default();
    assert!((p.mu() - 2.0 / (0.3 + 1.76)).abs() < 1e-15);
    assert!((p.rho() - (1.76 - 0.3) / (1.76 + 0.3)).abs() < 1e-15);
}

#[test]
fn exponents_must_be_odd_and_positive() {
    for (field, value) in [
        (Field::Law(Parameter::A), 8),
        (Field::Law(Parameter::A), -7),
        (Field::Law(Parameter::B), 0),
        (Field::Law(Parameter::B), 10),
    ] {
        let message = set_refused(field, Value::Integer(value));
        assert_eq!(
            message,
            format!("{} = {value}: must be a positive odd integer", field.name())
        );
        let message = refused(|p| {
            if field == Field::Law(Parameter::A) {
                p.a = value
            } else {
                p.b = value
            }
        });
        assert!(
            message.starts_with(&format!("{} = {value}", field.name())),
            "{message}"
        );
    }
}

#[test]
fn exponents_must_satisfy_a_less_than_b_less_than_2a() {
    for (a, b) in [(9, 9), (9, 7), (7, 15), (5, 11)] {
        let message = refused(|p| {
            p.a = a;
            p.b = b;
        });
        assert_eq!(
            message,
            format!("a = {a}, b = {b}: must satisfy a < b < 2a")
        );
    }
}

#[test]
fn gains_must_be_positive_and_hurwitz() {
    for field in [
        Field::Law(Parameter::K1),
        Field::Law(Parameter::K2),
        Field::Law(Parameter::K3),
        Field::Law(Parameter::Eta),
    ] {
        for value in [0.0, -1.0] {
            let message = set_refused(field, Value::Real(value));
            assert_eq!(message, format!("{} = {value}: must be > 0", field.name()));
        }
    }
    let message = refused(|p| p.k1 = 2000.0);
    assert_eq!(
        message,
        "k1 = 2000, k2 = 75, k3 = 15: must satisfy k2 * k3 > k1 (s^3 + k3 s^2 + k2 s + k1 Hurwitz)"
    );
}

#[test]
fn eigenvalue_bounds_must_be_positive_and_ordered() {
    for field in [
        Field::Law(Parameter::LambdaMinInvM),
        Field::Law(Parameter::LambdaMaxInvM),
    ] {
        let message = set_refused(field, Value::Real(0.0));
        assert_eq!(
            message,
            format!(
                "{} = 0: must be > 0 (M^-1 is positive definite)",
                field.name()
            )
        );
    }
    let message = refused(|p| p.lambda_min_inv_m = 2.0);
    assert_eq!(
        message,
        "lambda_min_invM = 2, lambda_max_invM = 1.76: must satisfy lambda_min_invM <= lambda_max_invM"
    );
}

#[test]
fn bound_coefficients_must_be_non_negative() {
    for field in [
        Field::Law(Parameter::C3),
        Field::Law(Parameter::C4),
        Field::Law(Parameter::C5),
        Field::Law(Parameter::Alpha1_0),
        Field::Law(Parameter::Alpha1_1),
    ] {
        let message = set_refused(field, Value::Real(-0.5));
        assert_eq!(message, format!("{} = -0.5: must be >= 0", field.name()));
        set_refusal_free(field, Value::Real(0.0));
    }
}

fn set_refusal_free(field: Field, value: Value) {
    let mut parameters = Parameters::default();
    parameters::set(&mut parameters, field, value).unwrap();
    assert_eq!(parameters::get(&parameters, field), value);
}

#[test]
fn rho_model_must_be_below_one() {
    for value in [1.0, -0.1, 1.5] {
        let message = set_refused(Field::Law(Parameter::RhoModel), Value::Real(value));
        assert_eq!(
            message,
            format!("rho_model = {value}: must satisfy 0 <= rho_model < 1")
        );
    }
}

#[test]
fn choices_accept_only_their_codes() {
    let message = set_refused(Field::Discretization, Value::Integer(4));
    assert_eq!(
        message,
        "discretization = 4: must be 0 (implicit), 1 (explicit), 2 (implicit, predicting s with the last step's disturbance) or 3 (inferred: 2 with a nominal model and qddot connected, 0 otherwise)"
    );
    let message = set_refused(Field::TorqueOutput, Value::Integer(4));
    assert_eq!(
        message,
        "torque_output = 4: must be 0 (the torque reached, v(t + h)), 1 (the mean to hold over the next step, v(t + h) + h v'/2), 2 (the mean over the step just taken, v(t + h) - h v'/2) or 3 (inferred from the master's hold with a nominal model and qddot connected; 0 otherwise)"
    );
    let message = set_refused(Field::InertiaEstimate, Value::Integer(-1));
    assert_eq!(
        message,
        "inertia_estimate = -1: must be 0 (scalar mu I from the eigenvalue bounds), 1 (the M_hat and F_hat inputs) or 2 (the nominal model packaged in the FMU)"
    );
}

#[test]
fn only_finite_numbers_and_the_right_type() {
    for field in Field::all().filter(|f| !f.is_integer()) {
        for value in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let message = set_refused(field, Value::Real(value));
            assert_eq!(
                message,
                format!("{} = {value}: must be a finite number", field.name())
            );
        }
        assert_eq!(
            set_refused(field, Value::Integer(1)),
            format!("{} = 1: is a Real parameter", field.name())
        );
    }
    for field in Field::all().filter(|f| f.is_integer()) {
        assert_eq!(
            set_refused(field, Value::Real(1.0)),
            format!("{} = 1: is an Integer parameter", field.name())
        );
    }
    let message = refused(|p| p.c5 = f64::NAN);
    assert_eq!(message, "c5 = NaN: must be a finite number");
}

#[test]
fn estimation_parameters_have_their_rules() {
    assert_eq!(
        set_refused(Field::Law(Parameter::ReachingSteps), Value::Real(0.5)),
        "reaching_steps = 0.5: must be >= 1"
    );
    for field in [
        Field::Law(Parameter::LipschitzAcceleration),
        Field::Law(Parameter::LipschitzReference),
    ] {
        assert_eq!(
            set_refused(field, Value::Real(0.0)),
            format!("{} = 0: must be > 0", field.name())
        );
    }
    assert_eq!(
        set_refused(Field::AccelerationSource, Value::Integer(4)),
        "acceleration_source = 4: must be 0 (the qddot input), 1 (estimated from qdot by a differentiator), 2 (estimated from qdot's change over each step) or 3 (inferred: the qddot input while it carries the arm's acceleration, 2 while it does not)"
    );
    assert_eq!(
        set_refused(Field::ReferenceDerivatives, Value::Integer(-1)),
        "reference_derivatives = -1: must be 0 (the q_d_dot, q_d_ddot, q_d_dddot inputs) or 1 (estimated from q_d)"
    );
    let message = refused(|p| p.estimation.lipschitz_reference = -3.0);
    assert_eq!(message, "lipschitz_reference = -3: must be > 0");
}
