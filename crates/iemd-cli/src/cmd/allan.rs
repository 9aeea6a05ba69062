//! `iemd allan`: overlapping Allan deviation of rate columns, the five IEEE 952
//! coefficients and the slope readings, as a table, JSON and an SVG plot.

use std::path::PathBuf;

use clap::Args as ClapArgs;
use iemd_core::allan::{self, NoiseReport, TauSet};
use serde_json::json;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{CliError, Result};
use crate::io::{self, Place, Table};
use crate::plot::{self, COLOURS, DrawResult, Figure};

/// Allan deviation of gyro rate columns (deg/s) with the IEEE Std 952 noise coefficients.
#[derive(Debug, ClapArgs)]
#[command(after_help = "\
Prints tau (s), the number of samples m and the overlapping Allan deviation per column
(input units, deg/s for gyro rates), then per column the least-squares coefficients
Q (deg), N (deg/h^0.5), B (deg/h), K (deg/h^1.5), R (deg/h^2) -- 'n/i' where a term is not
identified (its fitted C_n is negative) -- and the slope readings (N on the -1/2 line at
tau = 1 s, B = minimum / 0.6643, K on the +1/2 line at tau = 3 s).
Defaults: octave taus, the first column that is not the time column, fs from the time
column (1 / median step), else 100 Hz. The JSON schema is in the README.

Examples:
  iemd allan static.csv --columns gyro_x,gyro_y,gyro_z --plot allan.svg
  iemd allan static.csv --columns 2,3,4 --plot allan.png -q
  iemd allan gyro2_x.txt --fs 1 --taus decade --json -")]
pub struct Args {
    #[command(flatten)]
    src: super::InputColumns,
    /// Averaging times: octave (m = 1, 2, 4, ...), decade (1, 2, 5 per decade), all, or a number of log-spaced points.
    #[arg(long, default_value = "octave", value_name = "SET")]
    taus: String,
    /// Write the full report (Allan deviation with confidence bounds, coefficients, readings) as JSON to FILE (`-`: standard output, replacing the table).
    #[arg(long, value_name = "REPORT.json")]
    json: Option<String>,
    /// Write a log-log plot with slope guide lines and the readings marked; SVG or PNG by the extension.
    #[arg(long, value_name = "FILE.svg|FILE.png")]
    plot: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    let input = args.src.place();
    let report = args.json.as_deref().map(Place::parse);
    if let Some(r) = &report {
        io::check_not_input(r, &input, "--json")?;
        io::check_dir(r, "--json")?;
    }
    if let Some(p) = &args.plot {
        plot::check(p, &input, &[report.as_ref()])?;
    }
    let taus = TauSet::parse(&args.taus).map_err(|e| CliError::input(format!("--taus: {e}")))?;
    let req = args.src.request();
    let progress = crate::progress::Progress::new(req.columns.len().max(1), "axes", "reading");
    let table = io::read_table(&input, &req)?;
    io::warn_about_time(&table);
    progress.stage("allan");
    let reports: Vec<NoiseReport> = {
        let axes: Vec<&[f64]> = table.columns.iter().map(|c| c.values.as_slice()).collect();
        let per_axis = iemd_core::parallel::map_with_progress(
            true,
            &axes,
            |y| allan::noise_coefficients(y, table.fs, &taus),
            &progress.callback(),
        );
        per_axis
            .into_iter()
            .zip(&table.columns)
            .map(|(r, c)| {
                r.map_err(|e| CliError::input(format!("{}: column {}: {e}", table.source, c.name)))
            })
            .collect::<Result<_>>()?
    };
    progress.finish();
    if report != Some(Place::Std) {
        print!("{}", text_report(&table, &reports));
    }
    if let Some(r) = &report {
        let value = json_report(&table, &args.taus, &reports);
        io::write_atomic(r, |w| io::write_json(w, &value))?;
    }
    if let Some(p) = &args.plot {
        let fig = AllanFigure {
            names: table.columns.iter().map(|c| c.name.as_str()).collect(),
            reports: &reports,
        };
        plot::write(p, &fig)?;
    }
    Ok(())
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "n/i".to_string(), |v| format!("{v:.6}"))
}

fn text_report(table: &Table, reports: &[NoiseReport]) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let first = &reports[0].allan;
    let _ = writeln!(
        s,
        "# {}: {} samples at {} Hz",
        table.source, first.n_samples, table.fs
    );
    let _ = write!(s, "{:>14} {:>10}", "tau_s", "m");
    for c in &table.columns {
        let _ = write!(s, " {:>16}", format!("adev_{}", c.name));
    }
    s.push('\n');
    for i in 0..first.tau.len() {
        let _ = write!(s, "{:>14.6} {:>10}", first.tau[i], first.m[i]);
        for r in reports {
            let _ = write!(s, " {:>16.9e}", r.allan.adev[i]);
        }
        s.push('\n');
    }
    for (c, r) in table.columns.iter().zip(reports) {
        let k = &r.coefficients;
        let g = &r.readings;
        let _ = writeln!(
            s,
            "# {}: fit Q {} deg, N {} deg/h^0.5, B {} deg/h, K {} deg/h^1.5, R {} deg/h^2 ({} taus from {} s)",
            c.name,
            fmt_opt(k.q_deg),
            fmt_opt(k.n_deg_per_sqrt_h),
            fmt_opt(k.b_deg_per_h),
            fmt_opt(k.k_deg_per_h_1p5),
            fmt_opt(k.r_deg_per_h2),
            k.n_taus,
            k.from_tau_s
        );
        let _ = writeln!(
            s,
            "# {}: slopes N {} deg/h^0.5, B {}{} deg/h (at tau {} s{}), K {} deg/h^1.5",
            c.name,
            fmt_opt(g.n_deg_per_sqrt_h),
            if g.b_floor_reached { "" } else { "<= " },
            fmt_opt(g.b_deg_per_h),
            fmt_opt(g.b_tau_s),
            if g.b_floor_reached {
                ""
            } else {
                ", floor not reached"
            },
            fmt_opt(g.k_deg_per_h_1p5)
        );
        if !r.lines.is_empty() {
            let list: Vec<String> = r
                .lines
                .iter()
                .map(|l| {
                    format!(
                        "{:.4}-{:.4} Hz ({:.3e} rms)",
                        l.f_lo_hz,
                        l.f_hi_hz,
                        l.variance.sqrt()
                    )
                })
                .collect();
            let _ = writeln!(s, "# {}: spectral lines {}", c.name, list.join(", "));
        }
    }
    s
}

fn json_report(table: &Table, taus: &str, reports: &[NoiseReport]) -> serde_json::Value {
    let axes: Vec<_> = table
        .columns
        .iter()
        .zip(reports)
        .map(|(c, r)| {
            json!({
                "column": c.name,
                "allan": r.allan,
                "coefficients": r.coefficients,
                "readings": r.readings,
                "lines": r.lines,
            })
        })
        .collect();
    json!({
        "schema": "iemd.allan/1",
        "input": table.source,
        "fs_hz": table.fs,
        "fs_source": table.fs_source.as_str(),
        "samples": reports[0].allan.n_samples,
        "taus": taus,
        "units": {
            "tau": "s", "adev": "input unit (deg/s for gyro rates)",
            "q": "deg", "n": "deg/h^0.5", "b": "deg/h", "k": "deg/h^1.5", "r": "deg/h^2",
            "c": "(input unit)^2 s^n for C_n, n = -2..2; null = not identified",
            "lines": "f_lo_hz, f_hi_hz: Hz; variance: (input unit)^2 above the noise floor",
        },
        "axes": axes,
    })
}

/// The log-log plot of every axis, with slope guide lines and the readings of
/// the first axis marked.
struct AllanFigure<'a> {
    names: Vec<&'a str>,
    reports: &'a [NoiseReport],
}

impl Figure for AllanFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 650)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (names, reports) = (&self.names, self.reports);
        let positive = |v: &f64| *v > 0.0 && v.is_finite();
        let taus = reports.iter().flat_map(|r| r.allan.tau.iter().copied());
        let (t_lo, t_hi) = taus.fold((f64::MAX, f64::MIN), |(a, b), t| (a.min(t), b.max(t)));
        let lows = reports
            .iter()
            .flat_map(|r| r.allan.ci_low.iter().copied())
            .filter(positive);
        let highs = reports
            .iter()
            .flat_map(|r| r.allan.ci_high.iter().copied())
            .filter(positive);
        let y_lo = lows.fold(f64::MAX, f64::min);
        let y_hi = highs.fold(f64::MIN, f64::max);
        if !(y_lo < f64::MAX && y_hi > 0.0) {
            return Err("no positive Allan deviation to plot".into());
        }
        let (x0, x1) = (t_lo / 1.5, t_hi * 1.5);
        let (y0, y1) = (y_lo / 2.0, y_hi * 2.0);
        let mut chart = ChartBuilder::on(root)
            .caption("Overlapping Allan deviation", ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("tau (s)")
            .y_desc("Allan deviation (input unit, deg/s)")
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;

        // Slope guide lines through the first axis's curve: -1 through its first
        // fitted point, -1/2 through the N reading, 0 at the minimum, +1/2 through
        // the K reading, +1 through its last point.
        let r0 = &reports[0];
        let a0 = &r0.allan;
        let grey = RGBColor(150, 150, 150);
        let line = |slope: f64, tau: f64, dev: f64| move |t: f64| dev * (t / tau).powf(slope);
        let mut guides: Vec<(f64, f64, f64, &str)> = Vec::new();
        let from = r0.coefficients.from_tau_s;
        if let Some(j) = a0.tau.iter().position(|&t| t >= from) {
            guides.push((-1.0, a0.tau[j], a0.adev[j], "-1 (Q)"));
        }
        // Where the fit starts past a band-limited start of the curve (a sensor
        // that low-passes its output on chip), a line marks where.
        if a0.tau.first().is_some_and(|&t| from > t) && from > x0 && from < x1 {
            chart.draw_series(DashedLineSeries::new(
                vec![(from, y0), (from, y1)],
                3,
                3,
                grey.stroke_width(1),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("fit from {from} s"),
                (from * 1.05, y1 / 1.6),
                ("sans-serif", 13).into_font().color(&grey),
            )))?;
        }
        if let Some(n) = r0.readings.n_deg_per_sqrt_h {
            guides.push((-0.5, 1.0, n / 60.0, "-1/2 (N)"));
        }
        if let (Some(b), true) = (r0.readings.b_deg_per_h, r0.readings.b_floor_reached) {
            guides.push((0.0, 1.0, b * 0.6643 / 3600.0, "0 (B)"));
        }
        if let Some(k) = r0.readings.k_deg_per_h_1p5 {
            guides.push((0.5, 3.0, k / 216_000.0, "+1/2 (K)"));
        }
        if let (Some(&t), Some(&d)) = (a0.tau.last(), a0.adev.last()) {
            guides.push((1.0, t, d, "+1 (R)"));
        }
        for (slope, tau, dev, label) in guides {
            if dev.is_nan() || dev <= 0.0 {
                continue;
            }
            let f = line(slope, tau, dev);
            let pts: Vec<(f64, f64)> = (0..=60)
                .map(|i| x0 * (x1 / x0).powf(i as f64 / 60.0))
                .map(|t| (t, f(t)))
                .filter(|&(_, v)| v >= y0 && v <= y1)
                .collect();
            if pts.len() < 2 {
                continue;
            }
            chart.draw_series(DashedLineSeries::new(
                pts.clone(),
                6,
                4,
                grey.stroke_width(1),
            ))?;
            // Label near the end of the visible part of the line, but no further
            // right than 80% of the axis, so the text stays inside the plot.
            let right = x0 * (x1 / x0).powf(0.8);
            let last_fit = pts.iter().rposition(|p| p.0 <= right).unwrap_or(0);
            let (lx, ly) = pts[(pts.len() * 4 / 5).min(last_fit)];
            chart.draw_series(std::iter::once(Text::new(
                format!("slope {label}"),
                (lx, ly),
                ("sans-serif", 13).into_font().color(&grey),
            )))?;
        }

        for (i, (name, r)) in names.iter().zip(reports).enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let a = &r.allan;
            let pts: Vec<(f64, f64)> = a
                .tau
                .iter()
                .copied()
                .zip(a.adev.iter().copied())
                .filter(|p| positive(&p.1))
                .collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))?
                .label(name.to_string())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
            // Confidence bounds as vertical bars.
            for j in 0..a.tau.len() {
                if positive(&a.ci_low[j]) && positive(&a.ci_high[j]) {
                    chart.draw_series(LineSeries::new(
                        vec![
                            (a.tau[j], a.ci_low[j].max(y0)),
                            (a.tau[j], a.ci_high[j].min(y1)),
                        ],
                        colour.mix(0.5).stroke_width(1),
                    ))?;
                }
            }
        }

        // The readings of the first axis, marked and labelled.
        let g = &r0.readings;
        let mut marks: Vec<((f64, f64), String)> = Vec::new();
        if let Some(n) = g.n_deg_per_sqrt_h {
            marks.push(((1.0, n / 60.0), format!("N = {n:.3} deg/h^0.5")));
        }
        if let (Some(b), Some(t)) = (g.b_deg_per_h, g.b_tau_s) {
            let rel = if g.b_floor_reached { "=" } else { "<=" };
            marks.push(((t, b * 0.6643 / 3600.0), format!("B {rel} {b:.3} deg/h")));
        }
        if let Some(k) = g.k_deg_per_h_1p5 {
            marks.push(((3.0, k / 216_000.0), format!("K = {k:.3} deg/h^1.5")));
        }
        for (p, text) in marks {
            if p.0 < x0 || p.0 > x1 || p.1 < y0 || p.1 > y1 {
                continue;
            }
            chart.draw_series(std::iter::once(Cross::new(p, 7, BLACK.stroke_width(2))))?;
            chart.draw_series(std::iter::once(Text::new(
                text,
                (p.0 * 1.15, p.1 * 1.1),
                ("sans-serif", 14).into_font(),
            )))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        Ok(())
    }
}
