"""Co-simulates FiniteTimeController.fmu through fmpy (an importer this project
did not write) with a Python model of the 2-DOF vertical arm, and asserts
convergence, torque continuity, bit-identical rollback and error handling.

    python3 tests/python/fmpy_cosim.py path/to/FiniteTimeController.fmu
    python3 tests/python/fmpy_cosim.py path/to/FiniteTimeController.fmu --benchmark

With --benchmark it only times the 6 s co-simulation loop and prints the seconds.
"""
import math
import os
import shutil
import sys
import time

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, defaultCallbacks
from fmpy.validation import validate_fmu

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "campaign"))
from arm import Arm, reference  # noqa: E402

ARM = Arm()  # docs/law.md section 7


def main(path):
    problems = validate_fmu(path)
    assert not problems, f"fmpy.validate_fmu reports {problems}"
    print("fmpy.validate_fmu: no problems")

    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(path)
    messages = []

    def logger(env, name, status, category, message):
        messages.append((status, category.decode(), message.decode()))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = defaultCallbacks.allocateMemory
    callbacks.freeMemory = defaultCallbacks.freeMemory

    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ftc")
    fmu.instantiate(callbacks=callbacks)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    # This loop hands q'' under the torque acting from t on.
    fmu.setInteger([vr["acceleration_timing"]], [0])
    fmu.exitInitializationMode()

    inputs = [vr[f"{b}[{i}]"] for b in ("q", "qdot", "qddot", "q_d", "q_d_dot", "q_d_ddot", "q_d_dddot") for i in (1, 2)]
    v_ref = [vr["v[1]"], vr["v[2]"]]
    h, steps = 1e-3, 6000
    t, q, dq = 0.0, [0.3, -0.4], [0.0, 0.0]
    v = fmu.getReal(v_ref)
    errors, torques, state = [], [list(v)], None
    for k in range(steps):
        ddq = ARM.acceleration(t, q, dq, v)
        qd = reference(t)
        fmu.setReal(inputs, q + dq + ddq + qd[0] + qd[1] + qd[2] + qd[3])
        if k == 3000:
            state = fmu.getFMUstate()
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            first_try = fmu.getReal(v_ref)
            fmu.setFMUstate(state)
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        v_next = fmu.getReal(v_ref)
        if k == 3000:
            assert v_next == first_try, f"rollback is not bit-identical: {v_next} vs {first_try}"
            serialized = fmu.serializeFMUstate(state)
            fmu.freeFMUstate(state)
        vdot = fmu.getRealOutputDerivatives(v_ref, [1, 1])
        q, dq = ARM.step(t, h, q, dq, v, vdot, 4)
        t += h
        v = v_next
        torques.append(list(v))
        e = [q[i] - reference(t)[0][i] for i in range(2)]
        errors.append((t, math.hypot(*e)))

    late = max(err for (tt, err) in errors if tt >= 3.0)
    steps_v = [max(abs(b[i] - a[i]) for i in range(2)) for a, b in zip(torques, torques[1:])]
    variation = sum(abs(b[i] - a[i]) for a, b in zip(torques, torques[1:]) for i in range(2))
    print(f"||e|| on [3, 6] s at most {late:.2e}; max |dv| per step {max(steps_v):.3f} N m; total variation {variation:.1f} N m")
    # The figures README.md and docs/performance.md quote, held within 1.5x.
    assert 1.40e-7 / 1.5 <= late <= 1.5 * 1.40e-7, late
    assert 0.236 / 1.5 <= max(steps_v) <= 1.5 * 0.236, max(steps_v)
    assert 165.6 / 1.5 <= variation <= 1.5 * 165.6, variation

    # A serialized state restored into a fresh instance repeats the step bit for bit.
    second = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ftc2")
    second.instantiate(callbacks=callbacks)
    second.setupExperiment(startTime=0.0)
    second.enterInitializationMode()
    second.exitInitializationMode()
    restored = second.deSerializeFMUstate(serialized)
    second.setFMUstate(restored)
    second.freeFMUstate(restored)
    second.doStep(currentCommunicationPoint=3000 * h, communicationStepSize=h)
    assert second.getReal(v_ref) == first_try, "a deserialized state does not repeat the step"
    second.terminate()
    second.freeInstance()
    print("rollback and serialized state: bit-identical")

    # A NaN input is refused with fmi2Error and the instance goes on.
    before = fmu.getReal(v_ref)
    try:
        fmu.setReal([vr["q[1]"]], [float("nan")])
        raise AssertionError("a NaN input was accepted")
    except FMICallException as error:
        assert error.status == 3, error.status
    assert any("q[1] = NaN" in m for (_, _, m) in messages), messages
    assert fmu.getReal(v_ref) == before
    print("NaN input refused with fmi2Error; outputs unchanged")

    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)
    print("fmpy co-simulation: ok")


def benchmark(path, substeps=4):
    """Seconds for the 6 s co-simulation at h = 1 ms, first-order hold."""
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setInteger([vr["acceleration_timing"]], [0])
    fmu.exitInitializationMode()
    inputs = [vr[f"{b}[{i}]"] for b in ("q", "qdot", "qddot", "q_d", "q_d_dot", "q_d_ddot", "q_d_dddot") for i in (1, 2)]
    v_ref = [vr["v[1]"], vr["v[2]"]]
    h, t, q, dq = 1e-3, 0.0, [0.3, -0.4], [0.0, 0.0]
    v = fmu.getReal(v_ref)
    start = time.perf_counter()
    for k in range(6000):
        ddq = ARM.acceleration(t, q, dq, v)
        qd = reference(t)
        fmu.setReal(inputs, q + dq + ddq + qd[0] + qd[1] + qd[2] + qd[3])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        v_next = fmu.getReal(v_ref)
        vdot = fmu.getRealOutputDerivatives(v_ref, [1, 1])
        q, dq = ARM.step(t, h, q, dq, v, vdot, substeps)
        t += h
        v = v_next
    elapsed = time.perf_counter() - start
    e = math.hypot(*[q[i] - reference(t)[0][i] for i in range(2)])
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)
    print(f"seconds {elapsed:.4f} final error {e:.3e}")


if __name__ == "__main__":
    if "--benchmark" in sys.argv[2:]:
        benchmark(sys.argv[1])
    else:
        main(sys.argv[1])
