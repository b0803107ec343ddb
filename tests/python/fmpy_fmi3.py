"""The FMI 3.0 controller FMU through fmpy: validation, co-simulation of the
2-DOF vertical arm with the Python arm model, torques bit for bit those of the
FMI 2.0 FMU (n = 2 in that loop, n = 7 on the same open-loop inputs), n set
in Configuration Mode, FMU-state rollback, and the refusals of the standard.

    python3 tests/python/fmpy_fmi3.py FiniteTimeController3.fmu FMI2_2DOF.fmu FMI2_7DOF.fmu [PACKAGED3.fmu]

PACKAGED3.fmu, an FMI 3.0 FMU with a nominal model packaged, is validated too,
and its n checked fixed at the model's joints.
"""
import math
import os
import shutil
import sys
from ctypes import c_double, c_int32, c_uint32

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "campaign"))
from arm import Arm, reference  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from conformance import fmutool_check  # noqa: E402

ARM = Arm()
MOTION = ("q", "qdot", "qddot", "q_d", "q_d_dot", "q_d_ddot", "q_d_dddot")
H = 1e-3


class Fmi3Controller:
    """The FMI 3.0 FMU with n joints, initialized with acceleration_timing = 0."""

    def __init__(self, path, n=None, name="fmi3"):
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.unzipdir = extract(path)
        self.messages = []

        def log(env, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(logMessage=log)
        if n is not None:
            self.fmu.enterConfigurationMode()
            self.fmu.setUInt64([self.vr["n"]], [n])
            self.fmu.exitConfigurationMode()
        self.fmu.enterInitializationMode(startTime=0.0)
        self.n = self.fmu.getUInt64([self.vr["n"]])[0]
        self.fmu.setInt32([self.vr["acceleration_timing"]], [0])
        self.fmu.exitInitializationMode()

    def torque(self):
        return self.fmu.getFloat64([self.vr["v"]], nValues=self.n)

    def step(self, t, motion):
        self.fmu.setFloat64([self.vr[name] for name in MOTION], [x for vector in motion for x in vector])
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        return self.torque()

    def rate(self):
        vr = (c_uint32 * 1)(self.vr["v"])
        orders = (c_int32 * 1)(1)
        values = (c_double * self.n)()
        self.fmu.fmi3GetOutputDerivatives(self.fmu.component, vr, 1, orders, values, self.n)
        return list(values)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


class Fmi2Controller:
    def __init__(self, path, name="fmi2"):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.n = sum(1 for v in md.modelVariables if v.causality == "input" and v.name.startswith("q["))
        self.unzipdir = extract(path)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.setInteger([self.vr["acceleration_timing"]], [0])
        self.fmu.exitInitializationMode()
        self.inputs = [self.vr[f"{b}[{i + 1}]"] for b in MOTION for i in range(self.n)]
        self.v = [self.vr[f"v[{i + 1}]"] for i in range(self.n)]

    def torque(self):
        return self.fmu.getReal(self.v)

    def step(self, t, motion):
        self.fmu.setReal(self.inputs, [x for vector in motion for x in vector])
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        return self.torque()

    def rate(self):
        return self.fmu.getRealOutputDerivatives(self.v, [1] * self.n)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def closed_loop(controller, steps=6000):
    """The 2-DOF arm of docs/law.md section 7 under `controller`: torques, and ||e|| at each t."""
    t, q, dq = 0.0, [0.3, -0.4], [0.0, 0.0]
    v = controller.torque()
    torques, errors = [list(v)], []
    for _ in range(steps):
        ddq = ARM.acceleration(t, q, dq, v)
        v_next = controller.step(t, [q, dq, ddq, *reference(t)])
        q, dq = ARM.step(t, H, q, dq, v, controller.rate(), 4)
        t += H
        v = v_next
        torques.append(list(v))
        e = [q[i] - reference(t)[0][i] for i in range(2)]
        errors.append((t, math.hypot(*e)))
    return torques, errors


def open_loop_motion(n, k):
    """Deterministic inputs for n joints at step k: a slowly drifting arm and reference."""
    t = k * H
    q = [0.2 * math.sin(0.7 * t + i) for i in range(n)]
    dq = [0.14 * math.cos(0.7 * t + i) for i in range(n)]
    ddq = [-0.098 * math.sin(0.7 * t + i) for i in range(n)]
    qd = [0.25 * math.sin(t + 0.5 * i) for i in range(n)]
    return [q, dq, ddq, qd, [0.25 * math.cos(t + 0.5 * i) for i in range(n)],
            [-0.25 * math.sin(t + 0.5 * i) for i in range(n)], [-0.25 * math.cos(t + 0.5 * i) for i in range(n)]]


def expect_refusal(call, messages, *words):
    before = len(messages)
    try:
        call()
    except FMICallException as error:
        assert error.status == 3, error.status
    else:
        raise AssertionError(f"accepted; expected a refusal naming {words}")
    logged = " ".join(m for (_, _, m) in messages[before:])
    for word in words:
        assert word in logged, f"{word!r} not in {logged!r}"
    return logged


def main(fmu3, fmu2_two, fmu2_seven, packaged=None):
    problems = validate_fmu(fmu3)
    assert not problems, f"fmpy.validate_fmu reports {problems}"
    print("fmpy.validate_fmu (FMI 3.0): no problems")
    for path in filter(None, (fmu3, packaged)):
        compliant, text = fmutool_check(path, "3.0")
        assert compliant, text
    print("fmutool -check (fmu-manipulation-toolbox): compliant with FMI 3.0, no semantic error")

    # The 2-DOF closed loop, through both versions.
    three = Fmi3Controller(fmu3)
    assert three.n == 2
    two = Fmi2Controller(fmu2_two)
    torques3, errors3 = closed_loop(three)
    torques2, _ = closed_loop(two)
    assert torques3 == torques2, "the FMI 3.0 FMU's torques differ from the FMI 2.0 FMU's"
    late = max(err for (tt, err) in errors3 if tt >= 3.0)
    step = max(max(abs(b[i] - a[i]) for i in range(2)) for a, b in zip(torques3, torques3[1:]))
    print(f"2-DOF closed loop through fmpy, FMI 3.0: ||e|| on [3, 6] s at most {late:.2e}; "
          f"max |dv| per step {step:.3f} N m; 6001 torques equal to the FMI 2.0 FMU's bit for bit")
    # The figure docs/manual.md quotes, held within 1.5x.
    assert 1.40e-7 / 1.5 <= late <= 1.5 * 1.40e-7, late
    assert step < 0.5, step

    # Rollback and a serialized state, bit for bit.
    fmu, t = three.fmu, 6000 * H
    motion = open_loop_motion(2, 6000)
    state = fmu.getFMUState()
    first = three.step(t, motion)
    fmu.setFMUState(state)
    again = three.step(t, motion)
    assert first == again, (first, again)
    serialized = fmu.serializeFMUState(state)
    fmu.freeFMUState(state)
    fresh = Fmi3Controller(fmu3, name="fresh")
    restored = fresh.fmu.deserializeFMUState(serialized)
    fresh.fmu.setFMUState(restored)
    fresh.fmu.freeFMUState(restored)
    assert fresh.step(t, motion) == first
    fresh.close()
    print("FMI 3.0 rollback and serialized state: bit-identical")

    # Refusals: wrong sizes, a NaN, the structural parameter outside Configuration Mode.
    messages = three.messages
    expect_refusal(lambda: fmu.getFloat64([three.vr["v"]], nValues=3), messages, "nValues = 3", "2 values")
    expect_refusal(lambda: fmu.setFloat64([three.vr["q"]], [0.1]), messages, "nValues = 1", "2 values")
    expect_refusal(lambda: fmu.setFloat64([three.vr["q"]], [float("nan"), 0.0]), messages, "q[1] = NaN")
    expect_refusal(lambda: fmu.setUInt64([three.vr["n"]], [3]), messages, "n is a structural parameter", "Configuration Mode")
    expect_refusal(lambda: fmu.getInt32([three.vr["v"]], nValues=2), messages, "v (value reference", "Float64, not Int32")
    expect_refusal(lambda: fmu.enterConfigurationMode(), messages, "no Reconfiguration Mode")
    assert three.torque() == again
    print("refused with fmi3Error, each naming the variable: wrong nValues, NaN, n outside Configuration Mode, wrong type")
    three.close()
    two.close()

    # n chosen in Configuration Mode: out of range refused, 7 gives a 7-joint FMU.
    probe = FMU3Slave(guid=three.md.guid, unzipDirectory=extract(fmu3),
                      modelIdentifier=three.md.coSimulation.modelIdentifier, instanceName="probe")
    logged = []
    probe.instantiate(logMessage=lambda env, status, category, message: logged.append((status, category, message.decode())))
    probe.enterConfigurationMode()
    for bad in (0, 65):
        expect_refusal(lambda: probe.setUInt64([three.vr["n"]], [bad]), logged, f"n = {bad}", "1 to 64")
    expect_refusal(lambda: probe.setFloat64([three.vr["q"]], [0.0, 0.0]), logged, "Configuration Mode")
    probe.freeInstance()

    seven3 = Fmi3Controller(fmu3, n=7, name="seven")
    seven2 = Fmi2Controller(fmu2_seven, name="seven2")
    assert len(seven3.torque()) == 7
    for k in range(2000):
        motion = open_loop_motion(7, k)
        v3, v2 = seven3.step(k * H, motion), seven2.step(k * H, motion)
        assert v3 == v2, f"step {k}: {v3} vs {v2}"
        assert seven3.rate() == seven2.rate()
    print("n = 7 set in Configuration Mode: 2000 steps of torques and rates equal to the 7-joint FMI 2.0 FMU's bit for bit")
    seven3.close()
    seven2.close()
    if packaged:
        problems = validate_fmu(packaged)
        assert not problems, f"fmpy.validate_fmu reports {problems} for {packaged}"
        model = Fmi3Controller(packaged, name="packaged")
        joints = model.n
        assert model.fmu.getInt32([model.vr["inertia_estimate"]]) == [2]
        model.close()
        md = read_model_description(packaged)
        unzipdir = extract(packaged)
        logged = []
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fixed")
        fmu.instantiate(logMessage=lambda env, status, category, message: logged.append((status, category, message.decode())))
        fmu.enterConfigurationMode()
        n_reference = next(v.valueReference for v in md.modelVariables if v.name == "n")
        expect_refusal(lambda: fmu.setUInt64([n_reference], [joints - 1]), logged, f"nominal model of {joints} joints")
        fmu.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)
        print(f"packaged nominal model (FMI 3.0): validation clean; n = {joints}, fixed; inertia_estimate starts at 2")
    print("fmpy FMI 3.0: ok")


if __name__ == "__main__":
    main(*sys.argv[1:5])
