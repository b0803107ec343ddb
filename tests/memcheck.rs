//! A compact run over the C ABI for valgrind (CI runs this binary under
//! memcheck): instantiate, initialize, step, bad calls, FMU states taken,
//! serialized, restored and freed, reset, free. Calls the exported functions
//! in-process, with the description written beside a resources folder.

use ftc_fmi2::*;
use ftc_fmu::abi::*;
use ftc_fmu::description::model_description;
use ftc_fmu::variables::variables;
use std::ffi::CString;
use std::ptr::{null, null_mut};

#[test]
fn a_full_instance_lifecycle() {
    let folder = tempfile::tempdir().unwrap();
    let (text, guid) = model_description(3);
    std::fs::write(folder.path().join("modelDescription.xml"), text).unwrap();
    std::fs::create_dir(folder.path().join("resources")).unwrap();
    let resources = CString::new(format!("file://{}/resources", folder.path().display())).unwrap();
    let guid = CString::new(guid).unwrap();
    let callbacks = fmi2CallbackFunctions::default();
    unsafe {
        let c = fmi2Instantiate(
            c"memcheck".as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            resources.as_ptr(),
            &callbacks,
            0,
            1,
        );
        assert!(!c.is_null());
        let on = [c"logCalls".as_ptr()];
        assert_eq!(fmi2SetDebugLogging(c, 1, 1, on.as_ptr()), 0);
        assert_eq!(fmi2EnterInitializationMode(c), 0);
        assert_eq!(fmi2ExitInitializationMode(c), 0);
        let table = variables(3);
        let find = |name: String| {
            table
                .iter()
                .find(|v| v.name == name)
                .unwrap()
                .value_reference
        };
        let inputs: Vec<u32> = [
            "q",
            "qdot",
            "qddot",
            "q_d",
            "q_d_dot",
            "q_d_ddot",
            "q_d_dddot",
        ]
        .iter()
        .flat_map(|base| (1..=3).map(move |i| format!("{base}[{i}]")))
        .map(find)
        .collect();
        let values: Vec<f64> = (0..21).map(|k| 0.01 * k as f64).collect();
        let mut out = [0.0; 3];
        let v: Vec<u32> = (1..=3).map(|i| find(format!("v[{i}]"))).collect();
        let mut state = null_mut();
        for k in 0..300 {
            assert_eq!(
                fmi2SetReal(c, inputs.as_ptr(), inputs.len(), values.as_ptr()),
                0
            );
            assert_eq!(fmi2DoStep(c, k as f64 * 1e-3, 1e-3, 1), 0);
            assert_eq!(fmi2GetReal(c, v.as_ptr(), 3, out.as_mut_ptr()), 0);
            if k == 100 {
                assert_eq!(fmi2GetFMUstate(c, &mut state), 0);
            }
        }
        // Refused calls.
        assert_eq!(fmi2SetReal(c, inputs.as_ptr(), 1, &f64::NAN), 3);
        assert_eq!(fmi2SetReal(c, null(), 3, values.as_ptr()), 3);
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), 3);
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(c, state, &mut size), 0);
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size), 0);
        let mut restored = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(c, bytes.as_ptr(), size, &mut restored),
            0
        );
        assert_eq!(
            fmi2DeSerializeFMUstate(c, bytes.as_ptr(), size - 3, &mut restored),
            3
        );
        assert_eq!(fmi2SetFMUstate(c, restored), 0);
        assert_eq!(fmi2DoStep(c, 0.101, 1e-3, 1), 0);
        assert_eq!(fmi2FreeFMUstate(c, &mut restored), 0);
        assert_eq!(fmi2Reset(c), 0);
        // Two states left (the one taken at step 100 and this one) for
        // fmi2FreeInstance to free.
        assert_eq!(fmi2GetFMUstate(c, &mut restored), 0);
        fmi2FreeInstance(c);
    }
}
