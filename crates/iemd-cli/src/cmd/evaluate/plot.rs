//! SVG plots of `iemd evaluate` (plotters, SVG backend: text is SVG `<text>` laid
//! out by the viewer, measured with the font that `crate::plot` embeds). Log axes are drawn as log10 of the values on a
//! linear axis with 10^v tick labels, so one chart routine serves every plot.

use iemd_core::screen::Class;
use plotters::prelude::*;

use super::PlotData;

type Res<T> = std::result::Result<T, Box<dyn std::error::Error + 'static>>;

const COLOURS: [RGBColor; 6] = [
    RGBColor(120, 120, 120),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(214, 39, 40),
    RGBColor(255, 127, 14),
];

struct Series {
    name: String,
    pts: Vec<(f64, f64)>,
    colour: RGBColor,
    marks: bool,
}

struct Chart<'a> {
    title: String,
    x_desc: &'a str,
    y_desc: &'a str,
    log_x: bool,
    log_y: bool,
    /// Horizontal reference lines (value in data units, label).
    hlines: Vec<(f64, String)>,
}

fn draw_chart(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    c: &Chart,
    series: &[Series],
) -> Res<()> {
    let tx = |v: f64| if c.log_x { v.log10() } else { v };
    let ty = |v: f64| if c.log_y { v.log10() } else { v };
    let ok = |p: &(f64, f64)| {
        p.0.is_finite() && p.1.is_finite() && (!c.log_x || p.0 > 0.0) && (!c.log_y || p.1 > 0.0)
    };
    let data: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|s| {
            s.pts
                .iter()
                .filter(|p| ok(p))
                .map(|&(x, y)| (tx(x), ty(y)))
                .collect()
        })
        .collect();
    let all = data.iter().flatten();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    for (v, _) in &c.hlines {
        if !c.log_y || *v > 0.0 {
            y0 = y0.min(ty(*v));
            y1 = y1.max(ty(*v));
        }
    }
    if !(x0 <= x1 && y0 <= y1) {
        return Err("nothing to plot".into());
    }
    let pad = |a: f64, b: f64| {
        let d = if b > a { 0.05 * (b - a) } else { 0.5 };
        (a - d, b + d)
    };
    let (x0, x1) = pad(x0, x1);
    let (y0, y1) = pad(y0, y1);
    let mut chart = ChartBuilder::on(area)
        .caption(&c.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let fx = |v: &f64| {
        if c.log_x {
            format!("{:.0e}", 10f64.powf(*v))
        } else {
            format!("{v:.3}")
        }
    };
    let fy = |v: &f64| {
        if c.log_y {
            format!("{:.0e}", 10f64.powf(*v))
        } else {
            format!("{v:.3}")
        }
    };
    chart
        .configure_mesh()
        .x_desc(c.x_desc)
        .y_desc(c.y_desc)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .draw()?;
    for (v, label) in &c.hlines {
        if c.log_y && *v <= 0.0 {
            continue;
        }
        let y = ty(*v);
        chart.draw_series(DashedLineSeries::new(
            vec![(x0, y), (x1, y)],
            6,
            4,
            BLACK.mix(0.6).stroke_width(1),
        ))?;
        chart.draw_series(std::iter::once(Text::new(
            label.clone(),
            (x0 + 0.02 * (x1 - x0), y),
            ("sans-serif", 13).into_font(),
        )))?;
    }
    for (s, pts) in series.iter().zip(data) {
        let colour = s.colour;
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))?
            .label(s.name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        if s.marks {
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

fn render(
    size: (u32, u32),
    f: impl FnOnce(&DrawingArea<SVGBackend<'_>, plotters::coord::Shift>) -> Res<()>,
) -> Res<String> {
    crate::plot::register_font();
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE)?;
        f(&root)?;
        root.present()?;
    }
    Ok(out)
}

fn class_colour(c: Class) -> RGBColor {
    match c {
        Class::Noise => RGBColor(214, 39, 40),
        Class::Mixed => RGBColor(255, 127, 14),
        Class::Signal => RGBColor(31, 119, 180),
    }
}

/// Every plot, as (file name, SVG text).
pub fn all(p: &PlotData) -> Res<Vec<(String, String)>> {
    let mut files = Vec::new();
    // Signal before and after: the first 10 s.
    for sp in &p.signals {
        let (name, fs, truth, raw, den) = (sp.name, &sp.fs, &sp.truth, &sp.raw, &sp.denoised);
        let n = ((10.0 * fs) as usize).min(truth.len());
        let pts = |v: &[f64]| -> Vec<(f64, f64)> {
            v[..n]
                .iter()
                .enumerate()
                .map(|(k, &y)| (k as f64 / fs, y))
                .collect()
        };
        let mut series = vec![Series {
            name: "raw".into(),
            pts: pts(raw),
            colour: COLOURS[0],
            marks: false,
        }];
        for (i, (s, y)) in den.iter().enumerate() {
            series.push(Series {
                name: s.to_string(),
                pts: pts(y),
                colour: COLOURS[1 + i % (COLOURS.len() - 1)],
                marks: false,
            });
        }
        series.push(Series {
            name: "truth".into(),
            pts: pts(truth),
            colour: BLACK,
            marks: false,
        });
        let c = Chart {
            title: format!(
                "{name}: gyro rate before and after denoising (first {:.0} s)",
                n as f64 / fs
            ),
            x_desc: "time (s)",
            y_desc: "rate (deg/s)",
            log_x: false,
            log_y: false,
            hlines: vec![],
        };
        files.push((
            format!("signal_{name}.svg"),
            render((1000, 600), |a| draw_chart(a, &c, &series))?,
        ));
    }
    // IMFs coloured by class (the `paper` scheme's screening).
    for (name, d) in &p.screening {
        let r = &d.report;
        let rows = d.imfs.len() + 1;
        let svg = render((1000, 90 * rows as u32 + 60), |root| {
            let (top, rest) = root.split_vertically(40);
            top.draw(&Text::new(
                format!(
                    "{name}: IMFs by class (noise red, mixed orange, signal blue; j = {}, k = {} of {})",
                    r.j, r.k, r.n_imfs
                ),
                (10, 10),
                ("sans-serif", 18).into_font(),
            ))?;
            let panels = rest.split_evenly((rows, 1));
            for (i, area) in panels.iter().enumerate() {
                let (v, colour, label) = if i < d.imfs.len() {
                    let c = r.classes.get(i).copied().unwrap_or(Class::Signal);
                    (
                        &d.imfs[i],
                        class_colour(c),
                        format!("IMF {} ({c:?})", i + 1).to_lowercase(),
                    )
                } else {
                    (&d.residue, BLACK, "residue".to_string())
                };
                let k: Vec<f64> = (0..v.len()).map(|k| k as f64).collect();
                let pts = crate::plot::reduce(&k, v, 1000);
                let (lo, hi) = crate::plot::y_range([&pts[..]]);
                let mut ch = ChartBuilder::on(area)
                    .margin(2)
                    .y_label_area_size(70)
                    .build_cartesian_2d(0.0..v.len() as f64, lo..hi)?;
                ch.configure_mesh()
                    .disable_x_mesh()
                    .disable_y_mesh()
                    .x_labels(0)
                    .y_labels(3)
                    .y_label_formatter(&|v| format!("{v:.2}"))
                    .draw()?;
                ch.draw_series(LineSeries::new(pts, colour.stroke_width(1)))?;
                area.draw(&Text::new(label, (80, 4), ("sans-serif", 13).into_font()))?;
            }
            Ok(())
        })?;
        files.push((format!("imfs_{name}.svg"), svg));
    }
    // Bhattacharyya distances and ACF variances per IMF.
    let by_imf = |v: &dyn Fn(&iemd_core::Report) -> &Vec<f64>| -> Vec<Series> {
        p.screening
            .iter()
            .enumerate()
            .map(|(i, (name, d))| Series {
                name: format!("{name} (j {}, k {})", d.report.j, d.report.k),
                pts: v(&d.report)
                    .iter()
                    .enumerate()
                    .map(|(k, &y)| ((k + 1) as f64, y))
                    .collect(),
                colour: COLOURS[1 + i % (COLOURS.len() - 1)],
                marks: true,
            })
            .collect()
    };
    let bh = by_imf(&|r| &r.bhattacharyya);
    let c = Chart {
        title:
            "Bhattacharyya distance L(i) of each IMF to the signal (noise boundary j: largest jump)"
                .into(),
        x_desc: "IMF i",
        y_desc: "L(i)",
        log_x: false,
        log_y: false,
        hlines: vec![],
    };
    files.push((
        "bhattacharyya.svg".into(),
        render((1000, 600), |a| draw_chart(a, &c, &bh))?,
    ));
    let acf = by_imf(&|r| &r.acf_variance);
    let c = Chart {
        title: "Variance of each IMF's autocorrelation (signal boundary k: last below 0.01)".into(),
        x_desc: "IMF i",
        y_desc: "ACF variance",
        log_x: false,
        log_y: true,
        hlines: vec![(0.01, "threshold 0.01".into())],
    };
    files.push((
        "acf_variance.svg".into(),
        render((1000, 600), |a| draw_chart(a, &c, &acf))?,
    ));
    // Allan deviations of the static record.
    let al: Vec<Series> = p
        .allan
        .iter()
        .enumerate()
        .map(|(i, (s, t, d))| Series {
            name: s.to_string(),
            pts: t.iter().copied().zip(d.iter().copied()).collect(),
            colour: COLOURS[i % COLOURS.len()],
            marks: true,
        })
        .collect();
    let c = Chart {
        title: "Static test: overlapping Allan deviation, raw and denoised".into(),
        x_desc: "tau (s)",
        y_desc: "Allan deviation (deg/s)",
        log_x: true,
        log_y: true,
        hlines: vec![],
    };
    files.push((
        "allan.svg".into(),
        render((1000, 650), |a| draw_chart(a, &c, &al))?,
    ));
    // Position errors over the first outage.
    let (t, curves) = (&p.outage_t, &p.outage);
    let svg = render((1000, 900), |root| {
        let halves = root.split_evenly((2, 1));
        for (h, (area, axis)) in halves.iter().zip(["north", "east"]).enumerate() {
            let series: Vec<Series> = curves
                .iter()
                .enumerate()
                .map(|(i, (s, (n, e)))| Series {
                    name: s.to_string(),
                    pts: crate::plot::reduce(t, if h == 0 { n } else { e }, 750),
                    colour: COLOURS[i % COLOURS.len()],
                    marks: false,
                })
                .collect();
            let c = Chart {
                title: format!("Vehicle: {axis} position error over the first 20 s outage"),
                x_desc: "time since the outage began (s)",
                y_desc: "error (m)",
                log_x: false,
                log_y: false,
                hlines: vec![],
            };
            draw_chart(area, &c, &series)?;
        }
        Ok(())
    })?;
    files.push(("position_error.svg".into(), svg));
    Ok(files)
}
