//! What a run leaves behind: a summary table, time series as CSV, plots as SVG
//! and PNG.

use ftc_sim::{Summary, Trace};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn seconds(t: Option<f64>) -> String {
    t.map_or("never".into(), |t| format!("{t:.3} s"))
}

/// One row per run: when `||e||` stays below each threshold, the final and
/// peak error, the largest torque change in one step, the torque's total
/// variation, the peak torque and the actuators' work. A run that stopped
/// gives its reason instead.
pub fn summary_table(rows: &[(&str, Result<Summary, String>)]) -> String {
    let mut out = String::new();
    let thresholds: Vec<String> = rows
        .iter()
        .find_map(|(_, s)| s.as_ref().ok())
        .map(|s| {
            s.settling
                .iter()
                .map(|(threshold, _)| format!("‖e‖ ≤ {threshold:.0e} from"))
                .collect()
        })
        .unwrap_or_default();
    let columns = thresholds.len() + 6;
    let _ = writeln!(
        out,
        "| run | {} | final ‖e‖ | peak ‖e‖ | max Δv per step | total variation of v | peak torque | energy |",
        thresholds.join(" | ")
    );
    let _ = writeln!(out, "|---|{}", "---|".repeat(columns));
    for (label, summary) in rows {
        match summary {
            Ok(summary) => {
                let settling: Vec<String> =
                    summary.settling.iter().map(|(_, t)| seconds(*t)).collect();
                let _ = writeln!(
                    out,
                    "| {label} | {} | {:.2e} | {:.2e} | {:.3} N m | {:.1} N m | {:.1} N m | {:.1} J |",
                    settling.join(" | "),
                    summary.final_error,
                    summary.peak_error,
                    summary.max_torque_step,
                    summary.total_variation,
                    summary.peak_torque,
                    summary.energy
                );
            }
            Err(reason) => {
                let _ = writeln!(
                    out,
                    "| {label} | stopped: {reason} |{}",
                    " — |".repeat(columns - 1)
                );
            }
        }
    }
    out
}

/// t, then q, q', q_d, e, v, s per joint, then ||e|| and kappa.
pub fn write_csv(path: &Path, trace: &Trace) -> Result<(), String> {
    let n = trace.samples.first().map_or(0, |s| s.q().len());
    let mut text = String::from("t");
    for base in ["q", "qdot", "q_d", "e", "v", "s"] {
        for i in 1..=n {
            let _ = write!(text, ",{base}[{i}]");
        }
    }
    text.push_str(",e_norm,kappa\n");
    let zeros = vec![0.0; n];
    for sample in &trace.samples {
        let _ = write!(text, "{}", sample.t);
        let s = sample.s().unwrap_or(&zeros);
        for vector in [
            sample.q(),
            sample.qdot(),
            sample.q_d(),
            sample.e(),
            sample.v(),
            s,
        ] {
            for x in vector {
                let _ = write!(text, ",{x}");
            }
        }
        let _ = writeln!(text, ",{},{}", sample.e_norm, sample.kappa.unwrap_or(0.0));
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The quantity a chart shows, per joint or as a norm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// `||e||`, one panel, log scale.
    ErrorNorm,
    /// `|e_i|`, one panel per joint, log scale.
    JointError,
    /// `v_i`, one panel per joint.
    Torque,
    /// `|s_i|`, one panel per joint, log scale; runs without `s` are left out.
    SlidingVariable,
}

impl Quantity {
    fn title(self) -> &'static str {
        match self {
            Quantity::ErrorNorm => "tracking error ||e||",
            Quantity::JointError => "tracking error |e_i|",
            Quantity::Torque => "joint torque v_i",
            Quantity::SlidingVariable => "integral sliding variable |s_i|",
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Quantity::ErrorNorm | Quantity::JointError => "rad",
            Quantity::Torque => "N m",
            Quantity::SlidingVariable => "rad/s^2",
        }
    }

    fn log_scale(self) -> bool {
        self != Quantity::Torque
    }

    fn panels(self, n: usize) -> usize {
        if self == Quantity::ErrorNorm {
            1
        } else {
            n
        }
    }

    /// The plotted value of `joint` at one sample, `None` where the run has none.
    /// `(t, value)` of every sample that has the quantity, raised to `floor`
    /// where one is given (a log axis).
    fn points(self, trace: &Trace, joint: usize, floor: Option<f64>) -> Vec<(f64, f64)> {
        trace
            .samples
            .iter()
            .filter_map(|s| {
                let value = self.value(s, joint)?;
                Some((s.t, floor.map_or(value, |floor| value.max(floor))))
            })
            .collect()
    }

    fn value(self, sample: &ftc_sim::Sample, joint: usize) -> Option<f64> {
        match self {
            Quantity::ErrorNorm => Some(sample.e_norm),
            Quantity::JointError => Some(sample.e()[joint].abs()),
            Quantity::Torque => Some(sample.v()[joint]),
            Quantity::SlidingVariable => sample.s().map(|s| s[joint].abs()),
        }
    }
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(0, 0, 0),
];
const LOG_FLOOR: f64 = 1e-10;

fn draw_error(e: impl std::fmt::Display) -> String {
    format!("plotting: {e}")
}

/// Where plotters finds a font to measure and draw text (SVG and PNG alike):
/// `PLOT_FONT`, else common locations of DejaVu, Liberation, Arial.
fn register_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let mut candidates: Vec<PathBuf> = std::env::var_os("PLOT_FONT")
                .map(PathBuf::from)
                .into_iter()
                .collect();
            candidates.extend(
                [
                    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
                    "/usr/share/fonts/TTF/DejaVuSans.ttf",
                    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
                    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
                    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
                    "/System/Library/Fonts/Supplemental/Arial.ttf",
                    "/Library/Fonts/Arial.ttf",
                    "C:\\Windows\\Fonts\\arial.ttf",
                ]
                .map(PathBuf::from),
            );
            for path in &candidates {
                if let Ok(bytes) = std::fs::read(path) {
                    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                    if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                        .is_ok()
                    {
                        return Ok(());
                    }
                }
            }
            Err(
                "no TrueType font found for the plots' text: install one (Debian: \
                 fonts-dejavu-core) or set PLOT_FONT to a .ttf file"
                    .into(),
            )
        })
        .clone()
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    quantity: Quantity,
    runs: &[(&str, &Trace)],
) -> Result<(), String> {
    root.fill(&WHITE).map_err(draw_error)?;
    let n = runs
        .first()
        .and_then(|(_, t)| t.samples.first())
        .map_or(0, |s| s.q().len());
    let end = runs
        .iter()
        .filter_map(|(_, t)| t.samples.last())
        .map(|s| s.t)
        .fold(0.0, f64::max);
    let root = root
        .titled(quantity.title(), ("sans-serif", 22))
        .map_err(draw_error)?;
    let panels = quantity.panels(n);
    for (joint, area) in root.split_evenly((panels, 1)).into_iter().enumerate() {
        let values = || {
            runs.iter().flat_map(move |(_, t)| {
                t.samples
                    .iter()
                    .filter_map(move |s| quantity.value(s, joint))
            })
        };
        let (low, high) = values().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        if !low.is_finite() {
            continue;
        }
        let label = if panels == 1 {
            format!("[{}]", quantity.unit())
        } else {
            format!("joint {} [{}]", joint + 1, quantity.unit())
        };
        let mut builder = ChartBuilder::on(&area);
        builder
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(75);
        if quantity.log_scale() {
            let top = (high * 2.0).max(LOG_FLOOR * 10.0);
            let mut chart = builder
                .build_cartesian_2d(0.0..end, (LOG_FLOOR..top).log_scale())
                .map_err(draw_error)?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .y_desc(label)
                .y_label_formatter(&|y| format!("{y:.0e}"))
                .draw()
                .map_err(draw_error)?;
            for (k, (name, trace)) in runs.iter().enumerate() {
                let points = quantity.points(trace, joint, Some(LOG_FLOOR));
                series(&mut chart, points, k, name)?;
            }
            legend(&mut chart)?;
        } else {
            let pad = 0.05 * (high - low).max(1e-3);
            let mut chart = builder
                .build_cartesian_2d(0.0..end, (low - pad)..(high + pad))
                .map_err(draw_error)?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .y_desc(label)
                .draw()
                .map_err(draw_error)?;
            for (k, (name, trace)) in runs.iter().enumerate() {
                let points = quantity.points(trace, joint, None);
                series(&mut chart, points, k, name)?;
            }
            legend(&mut chart)?;
        }
    }
    root.present().map_err(draw_error)
}

fn series<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    points: Vec<(f64, f64)>,
    k: usize,
    name: &str,
) -> Result<(), String>
where
    X: plotters::coord::ranged1d::Ranged<ValueType = f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>,
{
    if points.is_empty() {
        return Ok(());
    }
    let color = COLORS[k % COLORS.len()];
    chart
        .draw_series(LineSeries::new(points, color.stroke_width(2)))
        .map_err(draw_error)?
        .label(name.to_string())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    Ok(())
}

fn legend<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
) -> Result<(), String>
where
    X: plotters::coord::ranged1d::Ranged<ValueType = f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(draw_error)
}

/// Draws `quantity` for every run into `<stem>.svg` and `<stem>.png` and
/// returns the two paths.
pub fn plot(
    stem: &Path,
    quantity: Quantity,
    runs: &[(&str, &Trace)],
) -> Result<[PathBuf; 2], String> {
    register_font()?;
    let n = runs
        .first()
        .and_then(|(_, t)| t.samples.first())
        .map_or(1, |s| s.q().len());
    let size = (1000, 140 + 260 * quantity.panels(n) as u32);
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    draw(
        SVGBackend::new(&svg, size).into_drawing_area(),
        quantity,
        runs,
    )?;
    draw(
        BitMapBackend::new(&png, size).into_drawing_area(),
        quantity,
        runs,
    )?;
    Ok([svg, png])
}
