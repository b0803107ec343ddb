"""A 2-DOF vertical arm with configurable links, rotor inertia, a tip payload
and a growing disturbance: M(q) q'' + H + G + D(t) = v (docs/law.md section 7
at its defaults)."""
import math
from dataclasses import dataclass, field

G = 9.81


@dataclass
class Arm:
    m1: float = 2.0
    m2: float = 1.0
    l1: float = 1.0
    l2: float = 0.8
    rotor: float = 0.5
    payload: float = 0.0
    disturbance_amplitude: float = 0.5
    disturbance_growth_power: float = 1.0
    frequencies: tuple = (2.0, 3.0)
    _derived: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        # Link 2 with the payload at its tip: mass, centre of mass, inertia about it.
        lc2_bare, i2_bare = self.l2 / 2, self.m2 * self.l2**2 / 12
        m2 = self.m2 + self.payload
        lc2 = (self.m2 * lc2_bare + self.payload * self.l2) / m2
        i2 = i2_bare + self.m2 * (lc2_bare - lc2) ** 2 + self.payload * (self.l2 - lc2) ** 2
        self._derived = dict(lc1=self.l1 / 2, i1=self.m1 * self.l1**2 / 12, m2=m2, lc2=lc2, i2=i2)

    def inertia(self, q):
        d = self._derived
        c2 = math.cos(q[1])
        m11 = d["i1"] + d["i2"] + self.m1 * d["lc1"] ** 2 + d["m2"] * (self.l1**2 + d["lc2"] ** 2 + 2 * self.l1 * d["lc2"] * c2) + self.rotor
        m12 = d["i2"] + d["m2"] * (d["lc2"] ** 2 + self.l1 * d["lc2"] * c2)
        m22 = d["i2"] + d["m2"] * d["lc2"] ** 2 + self.rotor
        return m11, m12, m22

    def disturbance(self, t):
        growth = (1 + t) ** self.disturbance_growth_power
        w1, w2 = self.frequencies
        return self.disturbance_amplitude * growth * math.sin(w1 * t), self.disturbance_amplitude * growth * math.cos(w2 * t)

    def acceleration(self, t, q, dq, v):
        d = self._derived
        m11, m12, m22 = self.inertia(q)
        hh = d["m2"] * self.l1 * d["lc2"] * math.sin(q[1])
        d1, d2 = self.disturbance(t)
        b1 = -hh * (2 * dq[0] * dq[1] + dq[1] ** 2) + G * ((self.m1 * d["lc1"] + d["m2"] * self.l1) * math.cos(q[0]) + d["m2"] * d["lc2"] * math.cos(q[0] + q[1])) + d1
        b2 = hh * dq[0] ** 2 + G * d["m2"] * d["lc2"] * math.cos(q[0] + q[1]) + d2
        r1, r2 = v[0] - b1, v[1] - b2
        det = m11 * m22 - m12 * m12
        return [(m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det]

    def step(self, t, h, q, dq, v, vdot, substeps=4):
        """RK4 over [t, t + h] with the torque ramping from v at rate vdot."""
        dt = h / substeps
        x = list(q) + list(dq)

        def f(tau, y):
            torque = [v[i] + tau * vdot[i] for i in range(2)]
            return y[2:] + self.acceleration(t + tau, y[:2], y[2:], torque)

        for k in range(substeps):
            tau = k * dt
            k1 = f(tau, x)
            k2 = f(tau + dt / 2, [x[i] + dt / 2 * k1[i] for i in range(4)])
            k3 = f(tau + dt / 2, [x[i] + dt / 2 * k2[i] for i in range(4)])
            k4 = f(tau + dt, [x[i] + dt * k3[i] for i in range(4)])
            x = [x[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(4)]
        return x[:2], x[2:]


def reference(t):
    a, w = (0.5, 0.4), (1.0, 1.5)
    return (
        [a[i] * math.sin(w[i] * t) for i in range(2)],
        [a[i] * w[i] * math.cos(w[i] * t) for i in range(2)],
        [-a[i] * w[i] ** 2 * math.sin(w[i] * t) for i in range(2)],
        [-a[i] * w[i] ** 3 * math.cos(w[i] * t) for i in range(2)],
    )
