//! The FMU's documentation/index.html and the README's variable table, both
//! made from the variable table.

use ftc_fmu::description::MODEL_NAME;
use ftc_fmu::parameters::{self, Value};
use ftc_fmu::variables::{variables, Location, Variable};

/// One row per group: `q[1..n]` stands for the vector, `M_hat[1..n,1..n]` for the matrix.
struct Row {
    name: String,
    causality: &'static str,
    unit: &'static str,
    default: String,
    description: String,
}

fn rows(n: usize) -> Vec<Row> {
    let defaults = ftc_fmu::parameters::start_parameters(false);
    let list = variables(n);
    let mut rows: Vec<Row> = Vec::new();
    let mut last_base = String::new();
    for variable in &list {
        let base = variable
            .name
            .split('[')
            .next()
            .unwrap_or(&variable.name)
            .to_string();
        if base == last_base {
            continue;
        }
        last_base = base.clone();
        rows.push(Row {
            name: display_name(variable, n),
            causality: variable.causality.name(),
            unit: variable.unit.unwrap_or(""),
            default: match variable.location {
                Location::Parameter(field) => match parameters::get(&defaults, field) {
                    Value::Real(x) => format!("{:.6}", x)
                        .trim_end_matches('0')
                        .trim_end_matches('.')
                        .to_string(),
                    Value::Integer(i) => i.to_string(),
                },
                Location::TorqueStart(_) => "0".into(),
                Location::TorqueLimit(_) => "0 (none)".into(),
                Location::Input(_) if base == "M_hat" => "identity".into(),
                Location::Input(_) => "0".into(),
                Location::Mu | Location::Rho | Location::Output(..) => "calculated".into(),
            },
            description: variable.description.clone(),
        });
    }
    rows
}

fn display_name(variable: &Variable, n: usize) -> String {
    let base = variable.name.split('[').next().unwrap_or(&variable.name);
    let commas = variable.name.matches(',').count();
    match (variable.name.contains('['), commas) {
        (false, _) => base.to_string(),
        (true, 0) => format!("{base}[1..{n}]"),
        (true, _) => format!("{base}[1..{n},1..{n}]"),
    }
}

/// The variable table as Markdown, vectors and matrices written over `1..n`.
pub fn markdown_table() -> String {
    let mut out = String::from(
        "| variable | causality | unit | default | meaning |\n|---|---|---|---|---|\n",
    );
    for row in rows(2) {
        let name = row.name.replace("1..2", "1..n");
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            name,
            row.causality,
            row.unit,
            row.default,
            row.description.replace('|', "\\|")
        ));
    }
    out
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// documentation/index.html for the FMU packaged for `n` joints.
pub fn index_html(n: usize) -> String {
    let mut table = String::new();
    for row in rows(n) {
        table.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(&row.name),
            row.causality,
            escape(row.unit),
            escape(&row.default),
            escape(&row.description)
        ));
    }
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{MODEL_NAME}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}}td,th{{border:1px solid #ccc;padding:.2em .5em}}table{{border-collapse:collapse}}code{{white-space:nowrap}}</style></head>
<body>
<h1>{MODEL_NAME} ({n} joints)</h1>
<p>A finite-time robust trajectory-tracking controller for a rigid manipulator
<code>M(q) q'' + H + G + D(t, q, q') = v</code>. It drives the tracking error
<code>e = q - q_d</code> and its first two derivatives to zero in finite time for any
arm whose inertia and forces obey the declared bounds, including disturbances that
grow without bound in time. The torque <code>v</code> is the integral of
<code>v' = Mh u + F_hat</code>, so it is continuous and does not chatter.</p>

<h2>The law</h2>
<ul>
<li>Exponents from odd <code>a &lt; b &lt; 2a</code>: <code>alpha3 = a/b</code>, <code>alpha2 = a/(2b-a)</code>, <code>alpha1 = a/(3b-2a)</code>.</li>
<li><code>psi = k3 e''^[alpha3] + k2 e'^[alpha2] + k1 e^[alpha1]</code>, <code>z' = psi</code>, <code>s = e'' - e''(t0) + z</code>.</li>
<li><code>E = c3 |q'| |q''| + c4 |q'|^3 + c5 |q'| + alpha1_0 + alpha1_1 t</code>, <code>beta = lambda_max_invM (|F_hat| + E)</code>.</li>
<li><code>kappa = (rho |u0| + beta + eta) / (1 - rho)</code> with <code>u0 = q_d''' - psi</code>.</li>
<li>Implicit step: <code>u = u0 - min(kappa, |s|/h) s/|s|</code>; <code>v(t+h) = v(t) + h (Mh u + F_hat)</code>.</li>
</ul>

<h2>Coupling</h2>
<p>Every step, set <code>q, qdot, qddot</code> (measured), <code>q_d</code> and its three
derivatives, and <code>F_hat</code> (0 without a model), call <code>fmi2DoStep</code>, and
read <code>v</code>. <code>v</code> has no direct feedthrough. For the smoothest torque,
step this FMU before the arm and let the arm see <code>v</code> ramp with the output
derivative <code>dv/dt</code> over the step (first-order hold); a zero-order hold also
works. Variable communication steps are supported.</p>

<h2>Choosing bounds and gains</h2>
<ul>
<li><code>lambda_min_invM</code>, <code>lambda_max_invM</code>: the extreme eigenvalues of
<code>M(q)^-1</code> over the workspace (sample <code>M</code> and widen by 10-20 %).
They set <code>mu</code> and <code>rho</code>; <code>rho</code> close to 1 (badly conditioned
<code>M</code>, light distal links) calls for <code>inertia_estimate = 1</code> with a
nominal <code>M_hat</code> and, ideally, its <code>F_hat</code>.</li>
<li><code>c3, c4, c5</code>: bounds of the parts of <code>F = M' q'' + H' + G'</code>
bilinear in <code>(q', q'')</code>, cubic and linear in <code>q'</code>;
<code>alpha1(t)</code> bounds <code>|dD/dt|</code>. Overestimates are harmless with the
implicit discretization (the gain is capped at <code>|s|/h</code>).</li>
<li>Gains from a bandwidth <code>lam</code>: <code>k1 = lam^3, k2 = 3 lam^2, k3 = 3 lam</code>.</li>
<li>For a planar arm, <code>finite-time-controller bounds</code> samples all of these over
the workspace and prints a ready <code>[controller]</code> table; a scenario file's
<code>[bounds]</code> section does the same before a run.</li>
</ul>

<h2>Convergence and chattering (2-DOF arm of the design, h = 1 ms, 6 s)</h2>
<p>Disturbance <code>0.5 (1 + t) (sin 2t, cos 3t)</code>, start 0.5 rad off the
reference, the defaults above. Measured with the Rust master and with fmpy (same
figures):</p>
<table><tr><th>master's hold</th><th>||e|| &le; 1e-4 from</th><th>||e|| &le; 1e-6 from</th><th>final ||e||</th><th>largest torque step</th><th>total variation of v</th></tr>
<tr><td>first-order (uses dv/dt)</td><td>2.200 s</td><td>2.742 s</td><td>4.1e-8</td><td>0.236 N m</td><td>165.6 N m</td></tr>
<tr><td>zero-order</td><td>2.322 s</td><td>never (ends 1.4e-5)</td><td>1.4e-5</td><td>0.236 N m</td><td>167.2 N m</td></tr>
<tr><td>zero-order, <code>discretization = 1</code> (explicit sign)</td><td>5.921 s</td><td>never</td><td>1.5e-5</td><td>0.614 N m</td><td>1520 N m (chatters)</td></tr>
</table>

<h2>Actuator limits</h2>
<p><code>torque_limit[i]</code> &gt; 0 holds <code>|v[i]|</code> at that limit: the torque
state itself is held (no wind-up) and <code>dv/dt</code> is the rate actually applied.
The output <code>saturated</code> (Real, discrete) counts the joints at their limit
after the last step.</p>

<h2>When qddot comes from an arm FMU: acceleration_timing</h2>
<p>A master that steps an arm FMU and this FMU side by side (Jacobi: fmpy's SSP
runner, libcosim, OMSimulator's weakly coupled systems) hands the controller the
arm's <code>qddot</code> of the step that just ended, under the torque held over it.
<code>acceleration_timing = 1</code>, the default, tells the law so, and it adds
<code>Mh^-1 (v_k - v_(k-1))</code>, the change its own last step made. A master or
loop that hands <code>qddot</code> under the torque acting from now on (Gauss-Seidel,
the controller first; a hand-written loop that evaluates the arm after setting the
torque) sets 0. Either wrong choice costs accuracy and can make the torque chatter;
the FMU then logs a warning that names this parameter among the causes.</p>

<h2>When q'' or the reference's derivatives are not measured</h2>
<p><code>acceleration_source = 2</code> estimates <code>q''</code> from <code>qdot</code>
as the step means: the change of <code>qdot</code> over a step is the mean of
<code>q''</code> over it, carried to the step's end with the torque changes the law
made; without noise it tracks within a few times the measured figures (8.7e-6
against 1.4e-7 on [4, 6] s at h = 1 ms), and velocity noise enters as about
<code>3 eps / h</code>. <code>acceleration_source = 1</code> uses an order-1 robust
exact differentiator instead (<code>lipschitz_acceleration</code> bounds the jerk),
with an error of order <code>lipschitz_acceleration h / k1</code> (3.3e-3) and more
torque variation. <code>reference_derivatives = 1</code> estimates
<code>q_d', q_d'', q_d'''</code> from <code>q_d</code> (order 4;
<code>lipschitz_reference</code> bounds the fifth derivative) at no cost in
accuracy. The <code>*_used</code> outputs show what the law used.</p>

<h2>Variables</h2>
<table><tr><th>variable</th><th>causality</th><th>unit</th><th>default</th><th>meaning</th></tr>
{table}</table>

<h2>Errors</h2>
<p>Non-finite inputs, parameters outside their rules, unknown value references, calls
out of sequence and non-positive steps are refused with <code>fmi2Error</code> and a
message (category <code>logStatusError</code>) naming the variable, the value and the
rule; the instance keeps its last good state and can go on once the master corrects
the call.</p>
</body></html>
"#
    )
}
