<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FiniteTimeController" guid="{ffafb7fb-bda2-0749-a1e7-31061cd31038}" description="Finite-time robust trajectory tracking for a robot manipulator: integral terminal sliding mode with a dynamic computed torque, continuous and chattering-free torque" version="0.1.0" generationTool="finite-time-controller 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="FiniteTimeController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="1" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
    </Unit>
    <Unit name="rad/s3">
      <BaseUnit s="-3" rad="1"/>
    </Unit>
    <Unit name="rad/s5">
      <BaseUnit s="-5" rad="1"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m/s">
      <BaseUnit kg="1" m="2" s="-3"/>
    </Unit>
    <Unit name="N.m/s2">
      <BaseUnit kg="1" m="2" s="-4"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="1/(kg.m2)">
      <BaseUnit kg="-1" m="-2"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="refused calls and values: which variable, which value, what was expected"/>
    <Category name="logStatusWarning" description="calls accepted with a caveat"/>
    <Category name="logEvents" description="what the model works out while it runs, once and whenever it changes"/>
    <Category name="logCalls" description="every FMI call and its status (debug logging)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="6.0" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="a" valueReference="0" description="numerator of the exponent a/b; odd, a &lt; b &lt; 2a" causality="parameter" variability="fixed" initial="exact">
      <Integer start="7"/>
    </ScalarVariable>
    <ScalarVariable name="b" valueReference="1" description="denominator of the exponent a/b; odd" causality="parameter" variability="fixed" initial="exact">
      <Integer start="9"/>
    </ScalarVariable>
    <ScalarVariable name="k1" valueReference="2" description="gain on e^[alpha1]; k2 k3 &gt; k1" causality="parameter" variability="fixed" initial="exact">
      <Real start="125.0"/>
    </ScalarVariable>
    <ScalarVariable name="k2" valueReference="3" description="gain on e&apos;^[alpha2]" causality="parameter" variability="fixed" initial="exact">
      <Real start="75.0"/>
    </ScalarVariable>
    <ScalarVariable name="k3" valueReference="4" description="gain on e&apos;&apos;^[alpha3]" causality="parameter" variability="fixed" initial="exact">
      <Real start="15.0"/>
    </ScalarVariable>
    <ScalarVariable name="lambda_min_invM" valueReference="5" description="lower bound of the eigenvalues of M(q)^-1 over the workspace" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/(kg.m2)" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="lambda_max_invM" valueReference="6" description="upper bound of the eigenvalues of M(q)^-1 over the workspace" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/(kg.m2)" start="1.76"/>
    </ScalarVariable>
    <ScalarVariable name="c3" valueReference="7" description="bound (5): coefficient of ||q&apos;|| ||q&apos;&apos;||" causality="parameter" variability="fixed" initial="exact">
      <Real start="4.0"/>
    </ScalarVariable>
    <ScalarVariable name="c4" valueReference="8" description="bound (5): coefficient of ||q&apos;||^3" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="c5" valueReference="9" description="bound (5): coefficient of ||q&apos;||" causality="parameter" variability="fixed" initial="exact">
      <Real start="30.0"/>
    </ScalarVariable>
    <ScalarVariable name="alpha1_0" valueReference="10" description="bound on ||dD/dt||: alpha1(t) = alpha1_0 + alpha1_1 t" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/s" start="2.5098824189185422"/>
    </ScalarVariable>
    <ScalarVariable name="alpha1_1" valueReference="11" description="growth rate of alpha1(t)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/s2" start="1.8027756377319946"/>
    </ScalarVariable>
    <ScalarVariable name="eta" valueReference="12" description="reaching margin of the sliding variable" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s3" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="inertia_estimate" valueReference="13" description="0: Mh = mu I from the eigenvalue bounds; 1: Mh = the M_hat input, with the F_hat input; 2: M_hat and F_hat from the nominal model packaged in the FMU (resources/nominal_model.json and its URDF), evaluated at each step" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="rho_model" valueReference="14" description="declared bound on ||M^-1 M_hat - I|| (&lt; 1), used when inertia_estimate = 1 or 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="discretization" valueReference="15" description="0: implicit unit vector (no chattering); 1: explicit sign (for comparison); 2: implicit, applied to s predicted over the step with the equivalent disturbance the last step revealed; 3 (the start value): inferred, 2 with a nominal model (inertia_estimate = 1 or 2) while qddot carries the arm&apos;s acceleration, 0 otherwise" causality="parameter" variability="fixed" initial="exact">
      <Integer start="3"/>
    </ScalarVariable>
    <ScalarVariable name="reaching_steps" valueReference="16" description="implicit step: u1 = -min(kappa, ||s|| / (reaching_steps h)) s/||s||; 1 for a measured qddot or the step means, about 10 with the differentiator" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="acceleration_source" valueReference="17" description="0: q&apos;&apos; from the qddot input; 1: estimated from qdot by an order-1 robust exact differentiator; 2: estimated from qdot&apos;s change over each step and the law&apos;s own torque changes (no timing: acceleration_timing then does not apply); 3 (the start value): inferred, the qddot input while it carries the arm&apos;s acceleration, 2 while it stays unchanged as qdot moves (not connected, or disconnected)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="3"/>
    </ScalarVariable>
    <ScalarVariable name="reference_derivatives" valueReference="18" description="0: the q_d_dot, q_d_ddot, q_d_dddot inputs; 1: estimated from q_d (order-4 robust exact differentiator)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="acceleration_timing" valueReference="19" description="0: the qddot input is the acceleration under the torque acting from this instant on; 1: under the torque of the step that just ended (an arm FMU&apos;s output in a Jacobi master), to which the law adds Mh^-1 (v_k - v_(k-1)); 2 (the start value): inferred from how qdot&apos;s change over each step departs from the qddot handed, in step with the torque&apos;s changes" causality="parameter" variability="fixed" initial="exact">
      <Integer start="2"/>
    </ScalarVariable>
    <ScalarVariable name="jump_estimate" valueReference="20" description="with acceleration_timing = 1 and inertia_estimate = 0: 0: the torque&apos;s change over mu; 1: the arm&apos;s response M^-1 identified from its own jumps while the loop runs (only under a master that does hand the acceleration of the step just ended; the start value; with acceleration_source = 3 and qddot not connected, identified from qdot and used to correct the estimate where the arm holds the torque handed out)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <ScalarVariable name="torque_output" valueReference="21" description="0: the output v is the torque reached at the step&apos;s end, v(t + h), to ramp with its derivative (first-order hold); 1: v(t + h) + h v&apos;/2, the mean over the next step of the torque continued at its rate, for a master that holds each output over the step from the point it is handed out at (zero-order hold: a Jacobi master, dependency order); 2: v(t + h) - h v&apos;/2, the mean of the torque over the step just taken, for a master that has the arm hold each output over the step that computed it (Gauss-Seidel, this FMU stepped first); 1 and 2 hand out a derivative of 0, so that a first-order hold holds them; 3 (the start value): inferred from the signals with a nominal model (inertia_estimate = 1 or 2) while qddot carries the arm&apos;s acceleration, 1 or 2 for the master&apos;s hold, 0 where it ramps the torque but 1 in Jacobi order; 0 otherwise" causality="parameter" variability="fixed" initial="exact">
      <Integer start="3"/>
    </ScalarVariable>
    <ScalarVariable name="lipschitz_acceleration" valueReference="22" description="bound on the jerk |q&apos;&apos;&apos;|, for the differentiator of qdot" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s3" start="1000.0"/>
    </ScalarVariable>
    <ScalarVariable name="lipschitz_reference" valueReference="23" description="bound on |d^5 q_d/dt^5|, for the differentiator of q_d" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s5" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="mu" valueReference="24" description="scalar inertia estimate 2 / (lambda_min_invM + lambda_max_invM)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="kg.m2"/>
    </ScalarVariable>
    <ScalarVariable name="rho" valueReference="25" description="bound in force on ||M^-1 Mh - I||: from the eigenvalue bounds, or rho_model" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="torque_limit[1]" valueReference="26" description="actuator limit |v[i]| &lt;= torque_limit[i]; 0 for none" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="torque_limit[2]" valueReference="27" description="actuator limit |v[i]| &lt;= torque_limit[i]; 0 for none" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="v_start[1]" valueReference="28" description="torque at the start time" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="v_start[2]" valueReference="29" description="torque at the start time" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q[1]" valueReference="30" description="measured joint position" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="31" description="measured joint position" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="qdot[1]" valueReference="32" description="measured joint velocity" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="qdot[2]" valueReference="33" description="measured joint velocity" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="qddot[1]" valueReference="34" description="measured joint acceleration" causality="input" variability="continuous">
      <Real unit="rad/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="qddot[2]" valueReference="35" description="measured joint acceleration" causality="input" variability="continuous">
      <Real unit="rad/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q_d[1]" valueReference="36" description="desired joint position" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q_d[2]" valueReference="37" description="desired joint position" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_dot[1]" valueReference="38" description="first derivative of the desired position" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_dot[2]" valueReference="39" description="first derivative of the desired position" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_ddot[1]" valueReference="40" description="second derivative of the desired position" causality="input" variability="continuous">
      <Real unit="rad/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_ddot[2]" valueReference="41" description="second derivative of the desired position" causality="input" variability="continuous">
      <Real unit="rad/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_dddot[1]" valueReference="42" description="third derivative of the desired position" causality="input" variability="continuous">
      <Real unit="rad/s3" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_dddot[2]" valueReference="43" description="third derivative of the desired position" causality="input" variability="continuous">
      <Real unit="rad/s3" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="F_hat[1]" valueReference="44" description="known estimate of F in M q&apos;&apos;&apos; + F = v&apos; (0 when no model is known; not read when inertia_estimate = 2)" causality="input" variability="continuous">
      <Real unit="N.m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="F_hat[2]" valueReference="45" description="known estimate of F in M q&apos;&apos;&apos; + F = v&apos; (0 when no model is known; not read when inertia_estimate = 2)" causality="input" variability="continuous">
      <Real unit="N.m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="M_hat[1,1]" valueReference="46" description="nominal inertia matrix M_hat(q), read when inertia_estimate = 1" causality="input" variability="continuous">
      <Real unit="kg.m2" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="M_hat[1,2]" valueReference="47" description="nominal inertia matrix M_hat(q), read when inertia_estimate = 1" causality="input" variability="continuous">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="M_hat[2,1]" valueReference="48" description="nominal inertia matrix M_hat(q), read when inertia_estimate = 1" causality="input" variability="continuous">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="M_hat[2,2]" valueReference="49" description="nominal inertia matrix M_hat(q), read when inertia_estimate = 1" causality="input" variability="continuous">
      <Real unit="kg.m2" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="v[1]" valueReference="50" description="joint torque command (no direct feedthrough; dv/dt as its first output derivative)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="v[2]" valueReference="51" description="joint torque command (no direct feedthrough; dv/dt as its first output derivative)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="e[1]" valueReference="52" description="tracking error q - q_d at the start of the last step" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="e[2]" valueReference="53" description="tracking error q - q_d at the start of the last step" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="s[1]" valueReference="54" description="integral sliding variable at the start of the last step" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="s[2]" valueReference="55" description="integral sliding variable at the start of the last step" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="e_norm" valueReference="56" description="||e|| at the start of the last step" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="kappa" valueReference="57" description="robust gain of the last step" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s3"/>
    </ScalarVariable>
    <ScalarVariable name="saturated" valueReference="58" description="number of joints whose torque ended the last step at torque_limit (0: no saturation)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="qddot_used[1]" valueReference="59" description="q&apos;&apos; the law used at the start of the last step: the qddot input, or its estimate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="qddot_used[2]" valueReference="60" description="q&apos;&apos; the law used at the start of the last step: the qddot input, or its estimate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_dot_used[1]" valueReference="61" description="q_d&apos; the law used: the input, or its estimate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_dot_used[2]" valueReference="62" description="q_d&apos; the law used: the input, or its estimate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_ddot_used[1]" valueReference="63" description="q_d&apos;&apos; the law used: the input, or its estimate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_ddot_used[2]" valueReference="64" description="q_d&apos;&apos; the law used: the input, or its estimate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_dddot_used[1]" valueReference="65" description="q_d&apos;&apos;&apos; the law used: the input, or its estimate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s3"/>
    </ScalarVariable>
    <ScalarVariable name="q_d_dddot_used[2]" valueReference="66" description="q_d&apos;&apos;&apos; the law used: the input, or its estimate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s3"/>
    </ScalarVariable>
    <ScalarVariable name="acceleration_in_force" valueReference="67" description="how the last step took q&apos;&apos;: 0 estimated from q&apos; (qddot not connected, or told so), 1 the qddot input, taken under the torque of the step that ended (Jacobi order) and corrected, 2 the qddot input, taken under the torque acting now and used as it is, 3 estimated from q&apos; and corrected to the torque acting now with the arm&apos;s response identified from q&apos; (the arm holds the torque handed out over each step), 4 estimated from q&apos;, what the torque each step computes moves the step means by taken out with the arm&apos;s response identified from q&apos; (the arm holds over each step the torque computed in it, or a first-order hold ramps it)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="torque_output_in_force" valueReference="68" description="the torque the last step handed out, as a torque_output code: 0 the torque reached, 1 the mean to hold over the next step, 2 the mean over the step just taken (with torque_output = 3, what was inferred)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="51" dependencies=""/>
      <Unknown index="52" dependencies=""/>
      <Unknown index="53" dependencies=""/>
      <Unknown index="54" dependencies=""/>
      <Unknown index="55" dependencies=""/>
      <Unknown index="56" dependencies=""/>
      <Unknown index="57" dependencies=""/>
      <Unknown index="58" dependencies=""/>
      <Unknown index="59" dependencies=""/>
      <Unknown index="60" dependencies=""/>
      <Unknown index="61" dependencies=""/>
      <Unknown index="62" dependencies=""/>
      <Unknown index="63" dependencies=""/>
      <Unknown index="64" dependencies=""/>
      <Unknown index="65" dependencies=""/>
      <Unknown index="66" dependencies=""/>
      <Unknown index="67" dependencies=""/>
      <Unknown index="68" dependencies=""/>
      <Unknown index="69" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="25" dependencies="6 7"/>
      <Unknown index="26" dependencies="6 7 14 15"/>
      <Unknown index="51" dependencies="29"/>
      <Unknown index="52" dependencies="30"/>
      <Unknown index="53" dependencies=""/>
      <Unknown index="54" dependencies=""/>
      <Unknown index="55" dependencies=""/>
      <Unknown index="56" dependencies=""/>
      <Unknown index="57" dependencies=""/>
      <Unknown index="58" dependencies=""/>
      <Unknown index="59" dependencies=""/>
      <Unknown index="60" dependencies=""/>
      <Unknown index="61" dependencies=""/>
      <Unknown index="62" dependencies=""/>
      <Unknown index="63" dependencies=""/>
      <Unknown index="64" dependencies=""/>
      <Unknown index="65" dependencies=""/>
      <Unknown index="66" dependencies=""/>
      <Unknown index="67" dependencies=""/>
      <Unknown index="68" dependencies=""/>
      <Unknown index="69" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
