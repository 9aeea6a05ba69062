//! Plots written by `--plot FILE`: SVG or PNG, chosen by the file's extension.
//!
//! Both come from one drawing per figure ([`Figure`]) through plotters: SVG by
//! its SVG backend (text as `<text>`, laid out by the viewer, so no font is
//! needed; the embedded font below only measures it), PNG by its RGB bitmap backend with text rasterised by ab_glyph from
//! the DejaVu Sans font embedded in the binary, then encoded by `png`. So the
//! two formats show the same thing and neither needs a system font.
//!
//! Long series are reduced before drawing to the minimum and maximum of each of
//! [`BUCKETS`] equal spans of samples, in time order: every extreme stays
//! visible and a plot of 1e7 samples costs O(N) to reduce and O(BUCKETS) to draw.

use std::error::Error;
use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{CliError, Result};
use crate::io::{self, Place};

/// Spans of samples a series is reduced to (two points each).
pub const BUCKETS: usize = 1500;

pub type DrawResult = std::result::Result<(), Box<dyn Error + 'static>>;

/// A figure that can be drawn on any plotters backend.
pub trait Figure {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static;
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Format {
    Svg,
    Png,
}

/// The format named by the extension of `path`; anything else is bad input.
pub fn format_of(path: &Path) -> Result<Format> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => Err(CliError::input(format!(
            "--plot {}: unsupported plot format; the name must end in .svg or .png",
            path.display()
        ))),
    }
}

/// Checks a `--plot` argument before any work: a known format, an existing
/// directory, not the input and none of the other outputs.
pub fn check(path: &Path, input: &Place, others: &[Option<&Place>]) -> Result<()> {
    format_of(path)?;
    let place = Place::File(path.to_path_buf());
    io::check_dir(&place, "--plot")?;
    io::check_not_input(&place, input, "--plot")?;
    if others.iter().flatten().any(|o| **o == place) {
        return Err(CliError::input(format!(
            "--plot {} names the same file as another output",
            path.display()
        )));
    }
    Ok(())
}

/// Draws `fig` and writes it to `path` atomically, as SVG or PNG.
pub fn write(path: &Path, fig: &impl Figure) -> Result<()> {
    let bytes = render(format_of(path)?, fig)
        .map_err(|e| CliError::internal(format!("{}: plot failed: {e}", path.display())))?;
    io::write_atomic(&Place::File(path.to_path_buf()), |w| w.write_all(&bytes))
}

fn render(format: Format, fig: &impl Figure) -> std::result::Result<Vec<u8>, Box<dyn Error>> {
    // With ab_glyph enabled, plotters measures text with the registered font
    // for SVG too (the SVG itself still names the family and leaves drawing to
    // the viewer).
    register_font();
    let (w, h) = fig.size();
    match format {
        Format::Svg => {
            let mut out = String::new();
            {
                let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
                root.fill(&WHITE)?;
                fig.draw(&root)?;
                root.present()?;
            }
            Ok(out.into_bytes())
        }
        Format::Png => {
            let mut rgb = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                root.fill(&WHITE)?;
                fig.draw(&root)?;
                root.present()?;
            }
            let mut out = Vec::new();
            {
                let mut enc = png::Encoder::new(&mut out, w, h);
                enc.set_color(png::ColorType::Rgb);
                enc.set_depth(png::BitDepth::Eight);
                let mut writer = enc.write_header()?;
                writer.write_image_data(&rgb)?;
                writer.finish()?;
            }
            Ok(out)
        }
    }
}

/// Every font family the figures name maps to the embedded DejaVu Sans.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for family in ["sans-serif", "serif", "monospace"] {
            // The embedded font is a valid TrueType file; a failure would only
            // mean text is missing, which the draw then reports.
            let _ =
                plotters::style::register_font(family, FontStyle::Normal, dejavu::sans::regular());
        }
    });
}

/// Line colours for series that have no class.
pub const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// The series reduced to the minimum and maximum of each of `buckets` spans,
/// as (time, value) points in time order; short series are returned whole.
pub fn reduce(t: &[f64], x: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(t.len());
    if n <= 2 * buckets {
        return t.iter().copied().zip(x.iter().copied()).take(n).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets);
    for b in 0..buckets {
        let (lo, hi) = (b * n / buckets, (b + 1) * n / buckets);
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if x[i] < x[imin] {
                imin = i;
            }
            if x[i] > x[imax] {
                imax = i;
            }
        }
        let (a, c) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((t[a], x[a]));
        if c != a {
            out.push((t[c], x[c]));
        }
    }
    out
}

/// The time of each sample: the time column, or i / fs.
pub fn times(time: Option<&[f64]>, n: usize, fs: f64) -> Vec<f64> {
    match time {
        Some(t) => t.to_vec(),
        None => (0..n).map(|i| i as f64 / fs).collect(),
    }
}

/// A tick label: three significant digits, in exponent form only when the
/// number is very large or very small.
pub fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".to_string()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    }
}

/// The y range of some points, widened a little (and made non-empty).
pub fn y_range<'a>(series: impl IntoIterator<Item = &'a [(f64, f64)]>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for s in series {
        for &(_, y) in s {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    if lo > hi {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.05
    };
    (lo - pad, hi + pad)
}

/// One strip of a stack: `series` (points, colour) drawn over the time range,
/// with `label` on the left.
pub fn strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t_range: (f64, f64),
    label: &str,
    series: &[(&[(f64, f64)], RGBColor)],
    x_desc: Option<&str>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (y0, y1) = y_range(series.iter().map(|s| s.0));
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(15)
        .margin_top(4)
        .x_label_area_size(if x_desc.is_some() { 35 } else { 0 })
        .y_label_area_size(70)
        .build_cartesian_2d(t_range.0..t_range.1, y0..y1)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_labels(if area.dim_in_pixel().1 > 120 { 5 } else { 3 })
        .y_desc(label)
        .y_label_formatter(&|v| tick(*v))
        .light_line_style(WHITE);
    match x_desc {
        Some(d) => {
            mesh.x_desc(d);
        }
        None => {
            mesh.x_labels(0);
        }
    }
    mesh.draw()?;
    for (pts, colour) in series {
        chart.draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(1)))?;
    }
    Ok(())
}

/// One strip of a stack: its label and its series (points, colour).
pub struct Panel {
    pub label: String,
    pub series: Vec<(Vec<(f64, f64)>, RGBColor)>,
    /// Drawn taller than the others (the input and its result).
    pub tall: bool,
}

/// Strips over a common time axis, one column per axis of the input.
pub struct Stack {
    pub title: String,
    /// A second line under the title (what the colours mean).
    pub legend: String,
    pub columns: Vec<(String, Vec<Panel>)>,
    /// First and last time, seconds.
    pub t_range: (f64, f64),
}

const TALL: u32 = 200;
const SHORT: u32 = 80;
const HEAD: u32 = 70;
const COLUMN_HEAD: u32 = 24;
const FOOT: u32 = 35;
const COLUMN_WIDTH: u32 = 700;

impl Figure for Stack {
    fn size(&self) -> (u32, u32) {
        let height = self
            .columns
            .iter()
            .map(|(_, panels)| {
                panels
                    .iter()
                    .map(|p| if p.tall { TALL } else { SHORT })
                    .sum::<u32>()
            })
            .max()
            .unwrap_or(0);
        let cols = self.columns.len().max(1) as u32;
        (COLUMN_WIDTH * cols, HEAD + COLUMN_HEAD + height + FOOT)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.draw(&Text::new(
            self.title.clone(),
            (15, 12),
            ("sans-serif", 22).into_font(),
        ))?;
        root.draw(&Text::new(
            self.legend.clone(),
            (15, 42),
            ("sans-serif", 14).into_font().color(&RGBColor(80, 80, 80)),
        ))?;
        let body = root.margin(HEAD, 0, 0, 0);
        let columns = body.split_evenly((1, self.columns.len().max(1)));
        for (area, (name, panels)) in columns.iter().zip(&self.columns) {
            area.draw(&Text::new(
                name.clone(),
                (85, 4),
                ("sans-serif", 16).into_font(),
            ))?;
            let mut rest = area.margin(COLUMN_HEAD, 0, 0, 0);
            for (i, p) in panels.iter().enumerate() {
                let last = i + 1 == panels.len();
                let h = if p.tall { TALL } else { SHORT } + if last { FOOT } else { 0 };
                let (strip_area, below) = rest.split_vertically(h);
                let series: Vec<(&[(f64, f64)], RGBColor)> =
                    p.series.iter().map(|(s, c)| (s.as_slice(), *c)).collect();
                strip(
                    &strip_area,
                    self.t_range,
                    &p.label,
                    &series,
                    last.then_some("time (s)"),
                )?;
                rest = below;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reduce_keeps_every_extreme_in_time_order() {
        let n = 100_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.01).sin()).collect();
        x[31_337] = 9.0;
        x[77_777] = -9.0;
        let r = reduce(&t, &x, 500);
        assert!(r.len() <= 1000);
        assert!(r.contains(&(31_337.0, 9.0)) && r.contains(&(77_777.0, -9.0)));
        assert!(r.windows(2).all(|w| w[0].0 < w[1].0));
        let short = reduce(&t[..10], &x[..10], 500);
        assert_eq!(short.len(), 10);
    }

    #[test]
    fn tick_labels() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(123.4), "123");
        assert_eq!(tick(-1.5), "-1.50");
        assert_eq!(tick(0.01234), "0.0123");
        assert_eq!(tick(2.5e-5), "2.5e-5");
        assert_eq!(tick(3.0e6), "3.0e6");
    }

    #[test]
    fn unknown_extension_is_bad_input() {
        let e = format_of(Path::new("a.pdf")).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains(".svg or .png"), "{e}");
        assert_eq!(format_of(Path::new("A.PNG")).unwrap(), Format::Png);
    }
}
