within ;
package TwoLinkArm "The 2-DOF vertical arm of docs/law.md section 7, and the reference it tracks"

  model Arm "M(q) q'' + H(q, q') + G(q) + D(t) = v; rods with rotor inertia"
    parameter Real m1 = 2 "mass of link 1 [kg]";
    parameter Real m2 = 1 "mass of link 2 [kg]";
    parameter Real l1 = 1 "length of link 1 [m]";
    parameter Real l2 = 0.8 "length of link 2 [m]";
    parameter Real rotor = 0.5 "reflected rotor inertia per joint [kg m2]";
    parameter Real g = 9.81;
    parameter Real disturbance = 0.5 "D(t) = disturbance (1 + t) (sin 2t, cos 3t) [N m]";
    parameter Real q_start[2] = {0.3, -0.4};
    Modelica.Blocks.Interfaces.RealInput v[2] "joint torque [N m]";
    Modelica.Blocks.Interfaces.RealOutput q[2](start = q_start, each fixed = true) "joint angles [rad]";
    Modelica.Blocks.Interfaces.RealOutput qdot[2](each start = 0, each fixed = true) "joint rates [rad/s]";
    Modelica.Blocks.Interfaces.RealOutput qddot[2] "joint accelerations [rad/s2]";
  protected
    final parameter Real lc1 = l1 / 2;
    final parameter Real lc2 = l2 / 2;
    final parameter Real i1 = m1 * l1 ^ 2 / 12;
    final parameter Real i2 = m2 * l2 ^ 2 / 12;
    Real M[2, 2];
    Real bias[2];
    Real hh;
  equation
    hh = m2 * l1 * lc2 * sin(q[2]);
    M[1, 1] = i1 + i2 + m1 * lc1 ^ 2 + m2 * (l1 ^ 2 + lc2 ^ 2 + 2 * l1 * lc2 * cos(q[2])) + rotor;
    M[1, 2] = i2 + m2 * (lc2 ^ 2 + l1 * lc2 * cos(q[2]));
    M[2, 1] = M[1, 2];
    M[2, 2] = i2 + m2 * lc2 ^ 2 + rotor;
    bias[1] = -hh * (2 * qdot[1] * qdot[2] + qdot[2] ^ 2) + g * ((m1 * lc1 + m2 * l1) * cos(q[1]) + m2 * lc2 * cos(q[1] + q[2])) + disturbance * (1 + time) * sin(2 * time);
    bias[2] = hh * qdot[1] ^ 2 + g * m2 * lc2 * cos(q[1] + q[2]) + disturbance * (1 + time) * cos(3 * time);
    der(q) = qdot;
    der(qdot) = qddot;
    M * qddot = v - bias;
  end Arm;

  model Reference "q_d = (0.5 sin t, 0.4 sin 1.5t) and its first three derivatives"
    parameter Real a[2] = {0.5, 0.4};
    parameter Real w[2] = {1.0, 1.5};
    Modelica.Blocks.Interfaces.RealOutput q_d[2];
    Modelica.Blocks.Interfaces.RealOutput q_d_dot[2];
    Modelica.Blocks.Interfaces.RealOutput q_d_ddot[2];
    Modelica.Blocks.Interfaces.RealOutput q_d_dddot[2];
  equation
    for i in 1:2 loop
      q_d[i] = a[i] * sin(w[i] * time);
      q_d_dot[i] = a[i] * w[i] * cos(w[i] * time);
      q_d_ddot[i] = -a[i] * w[i] ^ 2 * sin(w[i] * time);
      q_d_dddot[i] = -a[i] * w[i] ^ 3 * cos(w[i] * time);
    end for;
  end Reference;

  model ArmAndReference "What the controller FMU is wired to: the arm's outputs and the reference"
    Arm arm;
    Reference reference;
    Modelica.Blocks.Interfaces.RealInput v[2];
    Modelica.Blocks.Interfaces.RealOutput q[2];
    Modelica.Blocks.Interfaces.RealOutput qdot[2];
    Modelica.Blocks.Interfaces.RealOutput qddot[2];
    Modelica.Blocks.Interfaces.RealOutput q_d[2];
    Modelica.Blocks.Interfaces.RealOutput q_d_dot[2];
    Modelica.Blocks.Interfaces.RealOutput q_d_ddot[2];
    Modelica.Blocks.Interfaces.RealOutput q_d_dddot[2];
  equation
    connect(v, arm.v);
    connect(arm.q, q);
    connect(arm.qdot, qdot);
    connect(arm.qddot, qddot);
    connect(reference.q_d, q_d);
    connect(reference.q_d_dot, q_d_dot);
    connect(reference.q_d_ddot, q_d_ddot);
    connect(reference.q_d_dddot, q_d_dddot);
  end ArmAndReference;
end TwoLinkArm;
