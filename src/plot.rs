//! Plots of analysis results (plotters), as SVG or PNG: frequency responses, time histories,
//! mode shapes. Each renders into memory, so that callers write files whole. Text uses the
//! embedded DejaVu Sans (see `assets/DejaVuSans.LICENSE`), so no system font is needed.

use plotters::coord::Shift;
use plotters::prelude::*;

/// Output formats.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Format {
    /// Scalable vector graphics.
    Svg,
    /// Portable network graphics (RGB, 8 bit).
    Png,
}

impl Format {
    /// The format a file name asks for, by its extension.
    pub fn of(path: &std::path::Path) -> Option<Format> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "svg" => Some(Format::Svg),
            "png" => Some(Format::Png),
            _ => None,
        }
    }
}

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn register_font() -> Result<(), PlotError> {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError("the embedded font is invalid".into()))
    }
}

/// Draws with `draw` onto a backend of `format` and returns the file's bytes.
macro_rules! render {
    ($format:expr, $draw:ident ( $($arg:expr),* )) => {{
        register_font()?;
        match $format {
            Format::Svg => {
                let mut svg = String::new();
                {
                    let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
                    $draw(&root, $($arg),*)?;
                    root.present().map_err(err)?;
                }
                Ok(svg.into_bytes())
            }
            Format::Png => {
                let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
                {
                    let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
                    $draw(&root, $($arg),*)?;
                    root.present().map_err(err)?;
                }
                let mut png = Vec::new();
                {
                    let mut enc = png::Encoder::new(&mut png, SIZE.0, SIZE.1);
                    enc.set_color(png::ColorType::Rgb);
                    enc.set_depth(png::BitDepth::Eight);
                    let mut w = enc.write_header().map_err(err)?;
                    w.write_image_data(&rgb).map_err(err)?;
                }
                Ok(png)
            }
        }
    }};
}

/// Plot size, pixels.
const SIZE: (u32, u32) = (900, 620);

/// A plotting failure.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the plot: {0}")]
pub struct PlotError(String);

fn err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

// Twelve distinguishable colours: a knee's ten bundles and its two contacts in one chart.
const COLORS: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(227, 119, 194),
    RGBColor(0, 0, 0),
    RGBColor(0, 0, 128),
];

/// A line of the chart's first palette colours, with its legend entry.
fn labelled_line<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    points: impl IntoIterator<Item = CT::From>,
    color: RGBColor,
    label: impl Into<String>,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
    CT::From: Clone + 'static,
{
    chart
        .draw_series(LineSeries::new(points, color.stroke_width(2)))
        .map_err(err)?
        .label(label)
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
    Ok(())
}

/// The legend box, upper right.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)
}

/// The range of `values` with a margin, never empty.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-12)
    };
    (lo - pad, hi + pad)
}

/// Magnitude (log scale) and phase against frequency; vertical lines mark `marks_hz`.
#[allow(clippy::too_many_arguments)]
pub fn frequency_response(
    format: Format,
    title: &str,
    quantity: &str,
    freq_hz: &[f64],
    magnitude: &[f64],
    phase_deg: &[f64],
    log_frequency: bool,
    marks_hz: &[f64],
) -> Result<Vec<u8>, PlotError> {
    render!(
        format,
        draw_frequency_response(
            title,
            quantity,
            freq_hz,
            magnitude,
            phase_deg,
            log_frequency,
            marks_hz
        )
    )
}

#[allow(clippy::too_many_arguments)]
fn draw_frequency_response<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    quantity: &str,
    freq_hz: &[f64],
    magnitude: &[f64],
    phase_deg: &[f64],
    log_frequency: bool,
    marks_hz: &[f64],
) -> Result<(), PlotError> {
    {
        root.fill(&WHITE).map_err(err)?;
        let (top, bottom) = root.split_vertically(SIZE.1 * 62 / 100);
        let (f0, f1) = (freq_hz[0], freq_hz[freq_hz.len() - 1]);
        let positive: Vec<f64> = magnitude.iter().copied().filter(|m| *m > 0.0).collect();
        let (mlo, mhi) = positive
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        let (mlo, mhi) = if positive.is_empty() {
            (1e-3, 1.0)
        } else {
            (mlo / 1.5, mhi * 1.5)
        };
        let marks: Vec<f64> = marks_hz
            .iter()
            .copied()
            .filter(|m| *m >= f0 && *m <= f1)
            .collect();
        macro_rules! panel {
            ($area:expr, $x:expr, $y:expr, $ydesc:expr, $data:expr, $caption:expr, $ylo:expr, $yhi:expr) => {{
                let mut chart = ChartBuilder::on(&$area)
                    .caption($caption, ("sans-serif", 18))
                    .margin_left(10)
                    .margin_right(30)
                    .margin_top(6)
                    .x_label_area_size(40)
                    .y_label_area_size(80)
                    .build_cartesian_2d($x, $y)
                    .map_err(err)?;
                chart
                    .configure_mesh()
                    .x_desc("frequency [Hz]")
                    .y_desc($ydesc)
                    .light_line_style(RGBColor(235, 235, 235))
                    .draw()
                    .map_err(err)?;
                for m in &marks {
                    chart
                        .draw_series(LineSeries::new(
                            [(*m, $ylo), (*m, $yhi)],
                            RGBColor(200, 200, 200).stroke_width(1),
                        ))
                        .map_err(err)?;
                }
                chart
                    .draw_series(LineSeries::new($data, COLORS[0].stroke_width(2)))
                    .map_err(err)?;
            }};
        }
        let mag = freq_hz
            .iter()
            .copied()
            .zip(magnitude.iter().copied())
            .filter(|(_, m)| *m > 0.0);
        let ph = freq_hz.iter().copied().zip(phase_deg.iter().copied());
        if log_frequency && f0 > 0.0 {
            panel!(
                top,
                (f0..f1).log_scale(),
                (mlo..mhi).log_scale(),
                quantity,
                mag,
                title,
                mlo,
                mhi
            );
            panel!(
                bottom,
                (f0..f1).log_scale(),
                -180.0f64..180.0,
                "phase [deg]",
                ph,
                "",
                -180.0,
                180.0
            );
        } else {
            panel!(
                top,
                f0..f1,
                (mlo..mhi).log_scale(),
                quantity,
                mag,
                title,
                mlo,
                mhi
            );
            panel!(
                bottom,
                f0..f1,
                -180.0f64..180.0,
                "phase [deg]",
                ph,
                "",
                -180.0,
                180.0
            );
        }
    }
    Ok(())
}

/// Magnitudes of several frequency responses on logarithmic axes, one line per series
/// (`(label, |H|)`), with a legend: a comparison of readings.
pub fn magnitudes(
    format: Format,
    title: &str,
    quantity: &str,
    freq_hz: &[f64],
    series: &[(String, Vec<f64>)],
) -> Result<Vec<u8>, PlotError> {
    render!(format, draw_magnitudes(title, quantity, freq_hz, series))
}

fn draw_magnitudes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    quantity: &str,
    freq_hz: &[f64],
    series: &[(String, Vec<f64>)],
) -> Result<(), PlotError> {
    {
        root.fill(&WHITE).map_err(err)?;
        let (f0, f1) = (freq_hz[0], freq_hz[freq_hz.len() - 1]);
        let (lo, hi) = series
            .iter()
            .flat_map(|(_, v)| v.iter().copied())
            .filter(|m| *m > 0.0 && m.is_finite())
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let (lo, hi) = if lo.is_finite() && hi > 0.0 {
            (lo / 1.5, hi * 1.5)
        } else {
            (1e-3, 1.0)
        };
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 18))
            .margin_left(10)
            .margin_right(30)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d((f0..f1).log_scale(), (lo..hi).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("frequency [Hz]")
            .y_desc(quantity)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        for (i, (name, v)) in series.iter().enumerate() {
            let points = freq_hz
                .iter()
                .copied()
                .zip(v.iter().copied())
                .filter(|(_, m)| *m > 0.0 && m.is_finite());
            labelled_line(&mut chart, points, COLORS[i % COLORS.len()], name.as_str())?;
        }
        draw_legend(&mut chart)?;
    }
    Ok(())
}

/// Time histories: one line per series, with a legend.
pub fn time_history(
    format: Format,
    title: &str,
    quantity: &str,
    t: &[f64],
    series: &[(String, Vec<f64>)],
) -> Result<Vec<u8>, PlotError> {
    lines(format, title, "time [s]", quantity, t, series)
}

/// Lines over a common abscissa `x` (labelled `x_label`, with its unit), one per series,
/// with a legend: time histories, quantities along a parameter.
pub fn lines(
    format: Format,
    title: &str,
    x_label: &str,
    quantity: &str,
    x: &[f64],
    series: &[(String, Vec<f64>)],
) -> Result<Vec<u8>, PlotError> {
    render!(format, draw_lines(title, x_label, quantity, x, series))
}

fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    quantity: &str,
    x: &[f64],
    series: &[(String, Vec<f64>)],
) -> Result<(), PlotError> {
    {
        root.fill(&WHITE).map_err(err)?;
        let (y0, y1) = range(series.iter().flat_map(|(_, v)| v.iter().copied()));
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 18))
            .margin_left(10)
            .margin_right(30)
            .x_label_area_size(40)
            .y_label_area_size(90)
            .build_cartesian_2d(x[0]..x[x.len() - 1], y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(quantity)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        for (i, (name, v)) in series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            labelled_line(
                &mut chart,
                x.iter().copied().zip(v.iter().copied()),
                color,
                name.as_str(),
            )?;
        }
        draw_legend(&mut chart)?;
    }
    Ok(())
}

/// Mode shapes as grouped bars: for every coordinate one bar per mode, each mode scaled to a
/// largest component of 1 (lumped coordinates are not points along a line, so no line joins
/// them).
pub fn mode_shapes(
    format: Format,
    title: &str,
    coordinates: &[&str],
    freq_hz: &[f64],
    shapes: &[Vec<f64>],
) -> Result<Vec<u8>, PlotError> {
    render!(
        format,
        draw_mode_shapes(title, coordinates, freq_hz, shapes)
    )
}

fn draw_mode_shapes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    coordinates: &[&str],
    freq_hz: &[f64],
    shapes: &[Vec<f64>],
) -> Result<(), PlotError> {
    {
        root.fill(&WHITE).map_err(err)?;
        // Each shape scaled to a largest component of 1, so modes compare at a glance.
        let scaled: Vec<Vec<f64>> = shapes
            .iter()
            .map(|s| {
                let m = s
                    .iter()
                    .fold(0.0f64, |a, v| a.max(v.abs()))
                    .max(f64::MIN_POSITIVE);
                s.iter().map(|v| v / m).collect()
            })
            .collect();
        let n = coordinates.len();
        let labels: Vec<String> = coordinates.iter().map(|c| c.to_string()).collect();
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 18))
            .margin_left(10)
            .margin_right(30)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(
                -0.5f64..(n as f64 - 0.5),
                // Headroom above the shapes for the legend, one line per mode.
                -1.15f64..(1.2 + 0.1 * scaled.len() as f64),
            )
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_labels(n.max(2))
            .x_label_formatter(&|x: &f64| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                    labels[i as usize].clone()
                } else {
                    String::new()
                }
            })
            .x_desc("coordinate")
            .y_desc("component, scaled to the largest = 1")
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        // Bars of one coordinate side by side, centred on the coordinate.
        let width = 0.8 / scaled.len().max(1) as f64;
        for (k, s) in scaled.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            let offset = (k as f64 - 0.5 * (scaled.len() as f64 - 1.0)) * width;
            chart
                .draw_series(s.iter().enumerate().map(|(i, v)| {
                    let x = i as f64 + offset;
                    Rectangle::new(
                        [(x - 0.45 * width, 0.0), (x + 0.45 * width, *v)],
                        color.filled(),
                    )
                }))
                .map_err(err)?
                .label(format!("mode {}: {:.3} Hz", k + 1, freq_hz[k]))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled())
                });
        }
        draw_legend(&mut chart)?;
    }
    Ok(())
}

/// Histograms, one panel per sample (a population's natural frequencies, one panel per mode),
/// in a grid; each panel marks its median.
pub fn histograms(
    format: Format,
    title: &str,
    x_desc: &str,
    panels: &[(String, Vec<f64>)],
) -> Result<Vec<u8>, PlotError> {
    render!(format, draw_histograms(title, x_desc, panels))
}

fn draw_histograms<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    panels: &[(String, Vec<f64>)],
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 18)).map_err(err)?;
    let cols = (panels.len() as f64).sqrt().ceil().max(1.0) as usize;
    let rows = panels.len().div_ceil(cols).max(1);
    let readable = |v: f64| {
        if (1e-3..1e6).contains(&v.abs()) {
            format!("{v:.4}")
        } else {
            format!("{v:.4e}")
        }
    };
    for (k, (area, (label, values))) in root
        .split_evenly((rows, cols))
        .iter()
        .zip(panels)
        .enumerate()
    {
        let mut finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        finite.sort_by(f64::total_cmp);
        let median = finite.get(finite.len() / 2).copied();
        let (mut lo, mut hi) = range(finite.iter().copied());
        // A sample that varies by less than 1e-7 of itself (rounding, or a coupling too weak to
        // matter) is drawn as one bar and said so: a histogram of such noise would look like a
        // distribution.
        let mut caption = label.clone();
        if let (Some(m), Some(a), Some(b)) = (median, finite.first(), finite.last())
            && b - a <= 1e-7 * m.abs()
        {
            finite.iter_mut().for_each(|v| *v = m);
            (lo, hi) = (m - 0.01 * m.abs().max(1e-12), m + 0.01 * m.abs().max(1e-12));
            caption = format!("{label}: {} for all", readable(m));
        }
        // Square-root rule, between 10 and 60 bins.
        let bins = ((finite.len() as f64).sqrt() as usize).clamp(10, 60);
        let width = (hi - lo) / bins as f64;
        let mut counts = vec![0usize; bins];
        for v in &finite {
            let b = (((v - lo) / width) as usize).min(bins - 1);
            counts[b] += 1;
        }
        let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 14))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(45)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_labels(4)
            .y_labels(4)
            .x_desc(x_desc)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        let color = COLORS[k % COLORS.len()];
        chart
            .draw_series(counts.iter().enumerate().map(|(b, &c)| {
                let x = lo + b as f64 * width;
                Rectangle::new([(x, 0.0), (x + width, c as f64)], color.mix(0.7).filled())
            }))
            .map_err(err)?;
        if let Some(median) = median {
            chart
                .draw_series(LineSeries::new(
                    [(median, 0.0), (median, top)],
                    BLACK.stroke_width(1),
                ))
                .map_err(err)?;
        }
    }
    Ok(())
}
