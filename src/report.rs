//! What a run leaves behind: a summary table, time series as CSV, plots as SVG.

use crate::sim::{Summary, Trace};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

fn seconds(t: Option<f64>) -> String {
    t.map_or("never".into(), |t| format!("{t:.3} s"))
}

/// One row per run: when `||e||` stays below each threshold, the final error,
/// the largest torque change in one step and the torque's total variation.
pub fn summary_table(rows: &[(&str, Summary)]) -> String {
    let mut out = String::new();
    let thresholds: Vec<String> = rows
        .first()
        .map(|(_, s)| {
            s.settling
                .iter()
                .map(|(threshold, _)| format!("≤ {threshold:.0e} from"))
                .collect()
        })
        .unwrap_or_default();
    let _ = writeln!(
        out,
        "| run | ‖e‖ {} | final ‖e‖ | max Δv per step | total variation of v | peak torque |",
        thresholds.join(" | ")
    );
    let _ = writeln!(
        out,
        "|---|{}---|---|---|---|",
        "---|".repeat(thresholds.len())
    );
    for (label, summary) in rows {
        let settling: Vec<String> = summary.settling.iter().map(|(_, t)| seconds(*t)).collect();
        let _ = writeln!(
            out,
            "| {label} | {} | {:.2e} | {:.3} N m | {:.1} N m | {:.1} N m |",
            settling.join(" | "),
            summary.final_error,
            summary.max_torque_step,
            summary.total_variation,
            summary.peak_torque
        );
    }
    out
}

/// t, then q, q_d, e, v, s per joint, then ||e|| and kappa.
pub fn write_csv(path: &Path, trace: &Trace) -> Result<(), String> {
    let n = trace.samples.first().map_or(0, |s| s.q().len());
    let mut text = String::from("t");
    for base in ["q", "q_d", "e", "v", "s"] {
        for i in 1..=n {
            let _ = write!(text, ",{base}[{i}]");
        }
    }
    text.push_str(",e_norm,kappa\n");
    for sample in &trace.samples {
        let _ = write!(text, "{}", sample.t);
        let zeros = vec![0.0; n];
        let s = sample.s().unwrap_or(&zeros);
        for vector in [sample.q(), sample.q_d(), sample.e(), sample.v(), s] {
            for x in vector {
                let _ = write!(text, ",{x}");
            }
        }
        let _ = writeln!(text, ",{},{}", sample.e_norm, sample.kappa.unwrap_or(0.0));
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

const COLORS: [RGBColor; 6] = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];

fn draw_error(e: impl std::fmt::Display) -> String {
    format!("plotting: {e}")
}

fn end_time(runs: &[(&str, &Trace)]) -> f64 {
    runs.iter()
        .filter_map(|(_, t)| t.samples.last())
        .map(|s| s.t)
        .fold(0.0, f64::max)
}

/// `||e||` of each run against time, on a log scale.
pub fn plot_tracking_error(path: &Path, runs: &[(&str, &Trace)]) -> Result<(), String> {
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_error)?;
    let end = end_time(runs);
    let floor = 1e-9;
    let top = runs
        .iter()
        .flat_map(|(_, t)| t.samples.iter().map(|s| s.e_norm))
        .fold(floor, f64::max)
        * 2.0;
    let mut chart = ChartBuilder::on(&root)
        .caption("tracking error ||e(t)||", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..end, (floor..top).log_scale())
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("||e|| [rad]")
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .draw()
        .map_err(draw_error)?;
    for (k, (label, trace)) in runs.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                trace.samples.iter().map(|s| (s.t, s.e_norm.max(floor))),
                &color,
            ))
            .map_err(draw_error)?
            .label(*label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(draw_error)?;
    root.present().map_err(draw_error)
}

/// The torque of each joint against time, one line per joint and run.
pub fn plot_torque(path: &Path, runs: &[(&str, &Trace)]) -> Result<(), String> {
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_error)?;
    let end = end_time(runs);
    let (low, high) = runs
        .iter()
        .flat_map(|(_, t)| t.samples.iter().flat_map(|s| s.v().iter().copied()))
        .fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let pad = 0.05 * (high - low).max(1.0);
    let mut chart = ChartBuilder::on(&root)
        .caption("joint torque v(t)", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..end, (low - pad)..(high + pad))
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("v [N m]")
        .draw()
        .map_err(draw_error)?;
    let mut color_index = 0;
    for (label, trace) in runs {
        let n = trace.samples.first().map_or(0, |s| s.v().len());
        for joint in 0..n {
            let color = COLORS[color_index % COLORS.len()];
            color_index += 1;
            chart
                .draw_series(LineSeries::new(
                    trace.samples.iter().map(|s| (s.t, s.v()[joint])),
                    &color,
                ))
                .map_err(draw_error)?
                .label(format!("{label}, v[{}]", joint + 1))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(draw_error)?;
    root.present().map_err(draw_error)
}
