//! Per-step cost: the law alone, and one full FMI step through the C ABI of the
//! packaged FMU (SetReal of the 7n inputs, DoStep, GetReal of the n torques)
//! next to a trivial FMU-shaped floor that stores inputs and returns zeros,
//! and the same step through the FMI 3.0 FMU's array calls.

#[path = "../tests/common/robots.rs"]
mod robots;

#[path = "../tests/common/fmi3_calls.rs"]
mod fmi3_calls;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use ftc_fmi2::*;
use ftc_fmu::variables::InputKind;
use ftc_law::{
    AccelerationTiming, Controller, Discretization, JumpEstimate, Measurement, Parameters,
    TorqueOutput,
};
use ftc_master::fmi3::Fmu3;
use ftc_master::Fmu;
use std::hint::black_box;

/// A mid-run measurement: errors of a few milliradians, nonzero rates.
fn inputs(n: usize) -> Vec<Vec<f64>> {
    let wave = |scale: f64, phase: f64| {
        (0..n)
            .map(|i| scale * (0.7 * i as f64 + phase).sin())
            .collect::<Vec<f64>>()
    };
    vec![
        wave(0.4, 0.1),
        wave(0.3, 0.5),
        wave(0.2, 0.9),
        wave(0.401, 0.1),
        wave(0.2995, 0.5),
        wave(0.21, 0.9),
        wave(0.1, 1.3),
        vec![0.0; n],
    ]
}

fn law_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("law step");
    let variants = [
        ("Implicit", Parameters::default()),
        (
            "Explicit",
            Parameters {
                discretization: Discretization::Explicit,
                ..Parameters::default()
            },
        ),
        (
            "Implicit, previous-step acceleration, identified response",
            Parameters {
                acceleration_timing: AccelerationTiming::PreviousTorque,
                jump_estimate: JumpEstimate::Identified,
                ..Parameters::default()
            },
        ),
        (
            "Predictive, torque to hold, previous-step acceleration",
            Parameters {
                discretization: Discretization::Predictive,
                torque_output: TorqueOutput::HeldMean,
                acceleration_timing: AccelerationTiming::PreviousTorque,
                ..Parameters::default()
            },
        ),
    ];
    for n in [2, 6, 7, 16] {
        for (name, parameters) in &variants {
            let mut controller = Controller::new(parameters, &vec![0.0; n]).unwrap();
            let x = inputs(n);
            let mut t = 0.0;
            group.bench_function(BenchmarkId::new(*name, n), |b| {
                b.iter(|| {
                    let m = Measurement {
                        t,
                        q: &x[0],
                        qdot: &x[1],
                        qddot: &x[2],
                        qddot_estimate: None,
                        q_d: &x[3],
                        q_d_dot: &x[4],
                        q_d_ddot: &x[5],
                        q_d_dddot: &x[6],
                        f_hat: &x[7],
                        m_hat: None,
                        torque_ramped: false,
                    };
                    controller.step(black_box(&m), 1e-3).unwrap();
                    t += 1e-3;
                    black_box(controller.torque()[0])
                })
            });
        }
    }
    group.finish();
}

/// The FFI and bookkeeping floor: an FMU-shaped set/step/get that does no law.
mod floor {
    use super::*;
    pub struct Trivial {
        pub values: [f64; 512],
    }
    pub unsafe extern "C" fn set_real(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *const fmi2Real,
    ) -> fmi2Status {
        let t = unsafe { &mut *(c as *mut Trivial) };
        for k in 0..nvr {
            let (r, v) = unsafe { (*vr.add(k), *value.add(k)) };
            if (r as usize) >= t.values.len() || !v.is_finite() {
                return 3;
            }
            t.values[r as usize] = v;
        }
        0
    }
    pub unsafe extern "C" fn do_step(
        _c: fmi2Component,
        _t: fmi2Real,
        h: fmi2Real,
        _n: fmi2Boolean,
    ) -> fmi2Status {
        if h > 0.0 {
            0
        } else {
            3
        }
    }
    pub unsafe extern "C" fn get_real(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        nvr: usize,
        value: *mut fmi2Real,
    ) -> fmi2Status {
        let t = unsafe { &*(c as *const Trivial) };
        for k in 0..nvr {
            unsafe { *value.add(k) = t.values[(*vr.add(k)) as usize % 512] };
        }
        0
    }
}

fn fmi_step(c: &mut Criterion) {
    let folder = tempfile::tempdir().unwrap();
    let mut group = c.benchmark_group("FMI step (7n SetReal, DoStep, n GetReal)");
    let path3 = folder.path().join("ftc3.fmu");
    ftc_packaging::write_file(&path3, &ftc_packaging::controller_fmu3().unwrap()).unwrap();
    let fmu3 = Fmu3::load(&path3).unwrap();
    for n in [2, 7] {
        let path = folder.path().join(format!("ftc{n}.fmu"));
        ftc_packaging::write_fmu(n, &path).unwrap();
        let fmu = Fmu::load(&path).unwrap();
        bench_fmi_step(&mut group, "FiniteTimeController", &fmu, n, &[], true);
        bench_fmi3_step(&mut group, &fmu3, n);
        // The coupling told instead of inferred, with the inertia's jump
        // estimate: the start values before the FMU inferred its coupling.
        let told = [
            ("acceleration_source", 0),
            ("acceleration_timing", 1),
            ("jump_estimate", 0),
        ];
        let label = "FiniteTimeController, the coupling told (acceleration_source = 0, acceleration_timing = 1, jump_estimate = 0)";
        bench_fmi_step(&mut group, label, &fmu, n, &told, false);
    }
    match robots::panda_chain(1.1) {
        Some(chain) => {
            let path = folder.path().join("panda.fmu");
            ftc_packaging::write_fmu_with_model(&chain, std::path::Path::new(""), &path).unwrap();
            let fmu = Fmu::load(&path).unwrap();
            let label = "FiniteTimeController, the Panda's nominal model packaged (inertia_estimate = 2)";
            bench_fmi_step(&mut group, label, &fmu, 7, &[], false);
        }
        None => eprintln!(
            "no Panda URDF (pip install example-robot-data): the packaged-model step is not measured"
        ),
    }
    group.finish();
}

/// The same step through the FMI 3.0 FMU with `n` set in Configuration Mode:
/// one fmi3SetFloat64 of the 7 input arrays, fmi3DoStep, one fmi3GetFloat64 of `v`.
fn bench_fmi3_step(
    group: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>,
    fmu: &Fmu3,
    n: usize,
) {
    let slave = fmu.instantiate("bench", false).unwrap();
    slave.enter_configuration_mode().unwrap();
    slave
        .set_uint64(&[fmu.value_reference("n").unwrap()], &[n as u64])
        .unwrap();
    slave.exit_configuration_mode().unwrap();
    slave.enter_initialization_mode(0.0).unwrap();
    slave.exit_initialization_mode().unwrap();
    let references: Vec<u32> = InputKind::MOTION
        .iter()
        .map(|kind| fmu.value_reference(kind.name()).unwrap())
        .collect();
    let values: Vec<f64> = inputs(n).into_iter().take(7).flatten().collect();
    let torque = [fmu.value_reference("v").unwrap()];
    let mut out = vec![0.0; n];
    let f = fmu.functions();
    let instance = slave.instance();
    let mut t = 0.0;
    group.bench_function(
        BenchmarkId::new("FiniteTimeController3 (FMI 3.0 arrays)", n),
        |b| {
            b.iter(|| unsafe {
                let mut status = (f.set_float64)(
                    instance,
                    references.as_ptr(),
                    references.len(),
                    values.as_ptr(),
                    values.len(),
                );
                status |= fmi3_calls::do_step(f.do_step, instance, t, 1e-3);
                status |= (f.get_float64)(instance, torque.as_ptr(), 1, out.as_mut_ptr(), n);
                assert_eq!(status, 0);
                t += 1e-3;
                black_box(out[0])
            })
        },
    );
}

/// One FMI step of `fmu` through its C functions, with the Integer
/// `choices` set at initialization, and with `floor` the same sequence on the
/// trivial FMU-shaped floor.
fn bench_fmi_step(
    group: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>,
    label: &str,
    fmu: &Fmu,
    n: usize,
    choices: &[(&str, i32)],
    floor: bool,
) {
    let slave = fmu.instantiate("bench", false).unwrap();
    slave.setup_experiment(0.0, None).unwrap();
    slave.enter_initialization_mode().unwrap();
    for &(name, code) in choices {
        slave
            .set_integer(&[fmu.value_reference(name).unwrap()], &[code])
            .unwrap();
    }
    slave.exit_initialization_mode().unwrap();
    let references: Vec<u32> = InputKind::MOTION
        .iter()
        .flat_map(|kind| (1..=n).map(move |i| format!("{}[{i}]", kind.name())))
        .map(|name| fmu.value_reference(&name).unwrap())
        .collect();
    let values: Vec<f64> = inputs(n).into_iter().take(7).flatten().collect();
    let torques: Vec<u32> = (1..=n)
        .map(|i| fmu.value_reference(&format!("v[{i}]")).unwrap())
        .collect();
    let mut out = vec![0.0; n];
    let functions = fmu.functions();
    let component = slave.component();
    let sequence = |set: fmi2SetRealTYPE,
                    step: fmi2DoStepTYPE,
                    get: fmi2GetRealTYPE,
                    component: fmi2Component,
                    t: f64,
                    out: &mut [f64]| unsafe {
        let mut status = set(
            component,
            references.as_ptr(),
            references.len(),
            values.as_ptr(),
        );
        status |= step(component, t, 1e-3, FMI2_TRUE);
        status |= get(component, torques.as_ptr(), torques.len(), out.as_mut_ptr());
        assert_eq!(status, 0);
    };
    let mut t = 0.0;
    group.bench_function(BenchmarkId::new(label, n), |b| {
        b.iter(|| {
            sequence(
                functions.set_real,
                functions.do_step,
                functions.get_real,
                component,
                t,
                &mut out,
            );
            t += 1e-3;
            black_box(out[0])
        })
    });
    if !floor {
        return;
    }
    let mut trivial = Box::new(floor::Trivial { values: [0.0; 512] });
    let trivial_component = &mut *trivial as *mut floor::Trivial as fmi2Component;
    group.bench_function(BenchmarkId::new("trivial FMU-shaped floor", n), |b| {
        b.iter(|| {
            sequence(
                floor::set_real,
                floor::do_step,
                floor::get_real,
                black_box(trivial_component),
                0.0,
                &mut out,
            );
            black_box(out[0])
        })
    });
}

/// The law's 3n fractional powers per step (n = 7): batched against `powf`.
fn powers(c: &mut Criterion) {
    use ftc_law::{signed_powers, Exponents};
    let x = Exponents::from_pair(7, 9);
    let exponents: Vec<f64> = (0..21)
        .map(|i| [x.alpha3, x.alpha2, x.alpha1][i / 7])
        .collect();
    let base: Vec<f64> = (0..21).map(|i| 0.01 * (i as f64 + 0.3).sin()).collect();
    let mut values = base.clone();
    let mut group = c.benchmark_group("21 signed powers (n = 7)");
    group.bench_function("batched, as the law does", |b| {
        b.iter(|| {
            signed_powers(black_box(&base), &exponents, &mut values);
            black_box(values[0])
        })
    });
    group.bench_function("powf one by one", |b| {
        b.iter(|| {
            for (v, (x, g)) in values.iter_mut().zip(base.iter().zip(&exponents)) {
                *v = black_box(*x).abs().powf(*g).copysign(*x);
            }
            black_box(values[0])
        })
    });
    group.finish();
}

criterion_group!(benches, law_step, fmi_step, powers);
criterion_main!(benches);
