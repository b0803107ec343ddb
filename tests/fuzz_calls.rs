//! Random call sequences with random (often hostile) arguments through the C
//! ABI. Invariants: nothing panics (no "internal error" is ever logged), every
//! status is one the standard defines, the state follows the standard's
//! machine, and every output read is finite. `PROPTEST_CASES` sets the count.

mod common;

use ftc_fmu::state;
use ftc_fmu::MachineState;
use ftc_master::{Fmu, FmuState, Slave};
use proptest::prelude::*;
use std::sync::OnceLock;

#[derive(Debug, Clone)]
enum Call {
    SetReal(u32, f64),
    SetInteger(u32, i32),
    GetReal(u32),
    DoStep { on_time: bool, h: f64 },
    EnterInitialization,
    ExitInitialization,
    Terminate,
    Reset,
    TakeState,
    RestoreState,
    RoundTripBytes { corrupt_at: Option<usize> },
    DebugLogging(bool),
}

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2.0..2.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
        1 => Just(1e12),
        1 => Just(0.0),
    ]
}

fn call(variables: u32) -> impl Strategy<Value = Call> {
    let reference =
        prop_oneof![8 => 0..variables, 1 => variables..variables + 10, 1 => Just(u32::MAX)];
    prop_oneof![
        6 => (reference.clone(), value()).prop_map(|(r, v)| Call::SetReal(r, v)),
        2 => (reference.clone(), -3..12i32).prop_map(|(r, v)| Call::SetInteger(r, v)),
        3 => reference.prop_map(Call::GetReal),
        6 => (any::<bool>(), prop_oneof![4 => 1e-4..5e-3f64, 1 => Just(0.0), 1 => Just(-1e-3), 1 => Just(f64::NAN)])
            .prop_map(|(on_time, h)| Call::DoStep { on_time, h }),
        1 => Just(Call::EnterInitialization),
        1 => Just(Call::ExitInitialization),
        1 => Just(Call::Terminate),
        1 => Just(Call::Reset),
        1 => Just(Call::TakeState),
        1 => Just(Call::RestoreState),
        1 => proptest::option::of(0..2000usize).prop_map(|corrupt_at| Call::RoundTripBytes { corrupt_at }),
        1 => any::<bool>().prop_map(Call::DebugLogging),
    ]
}

struct Loaded {
    _packaged: common::PackagedFmu,
    fmu: Fmu,
}

fn loaded() -> &'static Loaded {
    static LOADED: OnceLock<Loaded> = OnceLock::new();
    LOADED.get_or_init(|| {
        let packaged = common::package(2);
        let fmu = Fmu::load(&packaged.path).unwrap();
        Loaded {
            _packaged: packaged,
            fmu,
        }
    })
}

fn machine(slave: &Slave) -> Option<MachineState> {
    let taken = slave.get_state().ok()?;
    Some(
        state::deserialize(&slave.serialize_state(&taken).ok()?)
            .ok()?
            .machine,
    )
}

fn run(calls: &[Call]) -> Result<(), TestCaseError> {
    let fmu = &loaded().fmu;
    let slave = fmu.instantiate("fuzz", false).unwrap();
    let mut expected = MachineState::Instantiated;
    let mut time = 0.0;
    let mut saved: Option<(FmuState, MachineState, f64)> = None;
    for call in calls {
        let outcome = match call {
            Call::SetReal(r, v) => slave.set_real(&[*r], &[*v]).map(|_| ()),
            Call::SetInteger(r, v) => slave.set_integer(&[*r], &[*v]).map(|_| ()),
            Call::GetReal(r) => {
                let mut x = [0.0];
                let read = slave.get_real(&[*r], &mut x);
                if read.is_ok() {
                    prop_assert!(x[0].is_finite(), "read {} from vr {r}", x[0]);
                }
                read.map(|_| ())
            }
            Call::DoStep { on_time, h } => {
                let t = if *on_time { time } else { time + 0.5 };
                let stepped = slave.do_step(t, *h);
                if stepped.is_ok() {
                    time = t + h;
                }
                stepped.map(|_| ())
            }
            Call::EnterInitialization => slave
                .enter_initialization_mode()
                .map(|_| expected = MachineState::InitializationMode),
            Call::ExitInitialization => slave
                .exit_initialization_mode()
                .map(|_| expected = MachineState::StepComplete),
            Call::Terminate => slave
                .terminate()
                .map(|_| expected = MachineState::Terminated),
            Call::Reset => slave.reset().map(|_| {
                expected = MachineState::Instantiated;
                time = 0.0;
            }),
            Call::TakeState => slave.get_state().map(|s| saved = Some((s, expected, time))),
            Call::RestoreState => match &saved {
                Some((s, machine, t)) => slave.set_state(s).map(|_| {
                    expected = *machine;
                    time = *t;
                }),
                None => Ok(()),
            },
            Call::RoundTripBytes { corrupt_at } => match slave.get_state() {
                Ok(s) => {
                    let mut bytes = slave.serialize_state(&s).unwrap();
                    if let Some(at) = corrupt_at {
                        let at = at % bytes.len();
                        bytes[at] ^= 0x5a;
                    }
                    let back = slave.deserialize_state(&bytes);
                    prop_assert_eq!(
                        back.is_ok(),
                        corrupt_at.is_none(),
                        "corrupted bytes accepted or good ones refused"
                    );
                    if let Ok(back) = back {
                        slave.set_state(&back).unwrap();
                    }
                    Ok(())
                }
                Err(e) => Err(e),
            },
            Call::DebugLogging(on) => slave.set_debug_logging(*on, &[]).map(|_| ()),
        };
        if let Err(error) = &outcome {
            prop_assert!(
                matches!(
                    error.status,
                    ftc_fmi2::Status::Error | ftc_fmi2::Status::Discard
                ),
                "{error}"
            );
        }
        // fmi2GetFMUstate is allowed in every state but Fatal: where it is
        // refused, the instance must be in Fatal.
        match machine(&slave) {
            Some(actual) => prop_assert_eq!(actual, expected, "after {:?}", call),
            None => prop_assert_eq!(
                expected,
                MachineState::Fatal,
                "the state could not be read after {:?}",
                call
            ),
        }
    }
    let panicked = slave
        .log()
        .into_iter()
        .find(|r| r.message.contains("internal error"));
    prop_assert!(panicked.is_none(), "a panic was caught: {:?}", panicked);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { max_shrink_iters: 200, ..ProptestConfig::default() })]

    #[test]
    fn random_call_sequences_keep_the_invariants(calls in proptest::collection::vec(call(loaded().fmu.description().model_variables.variables.len() as u32), 1..60)) {
        run(&calls)?;
    }
}
