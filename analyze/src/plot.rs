//! Figures, PNG or SVG by the file extension: what every figure shares (the font, the
//! `Figure` trait and `render`, ranges, titles, legends), the snapshot of one frame
//! coloured by phase, and the figures of `studies` and `analyze sweep`. An analysis's
//! own figures are in its folder (`crate::analyses::*::figure`).
//!
//! plotters is built without system font libraries, so text uses the bundled DejaVu
//! Sans (`assets/DejaVuSans.ttf`, Bitstream Vera licence, see the file next to it),
//! registered once as `sans-serif` before the first figure.

use std::path::Path;
use std::sync::OnceLock;

use image::ImageEncoder;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{Error, Result};
use crate::partial::{Opener, create_partial, write_whole};
use crate::phase::{AnalyzedFrame, Phase};

pub(crate) const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn register_font() -> std::result::Result<(), String> {
    static REGISTERED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the bundled DejaVu Sans font could not be loaded".to_owned())
        })
        .clone()
}

pub(crate) type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Something that can draw itself on any plotters backend.
pub(crate) trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Draws `figure` into the file `path`, through its partial file ([`crate::partial`]):
/// a figure that cannot be drawn or written leaves no file.
pub(crate) fn render(figure: &impl Figure, path: &Path) -> Result<()> {
    render_through(figure, path, create_partial)
}

/// [`render`], opening the partial file with `open`. The figure is drawn in memory and
/// encoded there, so the file system's error is the only one its writes can meet.
pub(crate) fn render_through(figure: &impl Figure, path: &Path, open: Opener) -> Result<()> {
    let fail = |reason: String| Error::Plot {
        path: path.to_owned(),
        reason,
    };
    register_font().map_err(fail)?;
    let (width, height) = figure.size();
    let bytes = match path.extension().and_then(|e| e.to_str()) {
        Some("png") => {
            let mut pixels = vec![0u8; width as usize * height as usize * 3];
            {
                let root =
                    BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
                figure.draw(&root).map_err(|e| fail(e.to_string()))?;
                root.present().map_err(|e| fail(e.to_string()))?;
            }
            let mut png = Vec::new();
            image::codecs::png::PngEncoder::new(&mut png)
                .write_image(&pixels, width, height, image::ColorType::Rgb8)
                .map_err(|e| fail(e.to_string()))?;
            png
        }
        Some("svg") => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, (width, height)).into_drawing_area();
                figure.draw(&root).map_err(|e| fail(e.to_string()))?;
                root.present().map_err(|e| fail(e.to_string()))?;
            }
            text.into_bytes()
        }
        _ => {
            return Err(Error::OutputFormat {
                path: path.to_owned(),
                allowed: "`.png`, `.svg`",
            });
        }
    };
    write_whole(path, &bytes, open)
}

/// Padded range of finite values; `fallback` when there are none.
pub(crate) fn range(
    values: impl Iterator<Item = f64>,
    fallback: (f64, f64),
) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { fallback };
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-12)
    };
    (lo - pad)..(hi + pad)
}

/// What a figure says about the drive phase of its frames (temperatures at a fixed
/// phase differ by 20–40 % between mid-stroke and the plate's lowest point): the phase,
/// or how far the frames' phases spread.
pub fn drive_phase_note(phases: &[f64]) -> String {
    let spread = crate::ramp::phase_spread(phases);
    match phases.first() {
        None => "drive phase: no frame".to_owned(),
        Some(p) if spread < 1e-9 => format!("frames at drive phase {p:.3} rad"),
        Some(p) => format!(
            "frames at drive phases within {} rad of {p:.3} rad",
            short_angle(spread)
        ),
    }
}

/// An angle for a subtitle: two decimals, or two significant digits below 0.01.
pub(crate) fn short_angle(a: f64) -> String {
    if a < 0.01 {
        format!("{a:.1e}")
    } else {
        format!("{a:.2}")
    }
}

/// Γ for a label: at most six decimals, trailing zeros dropped (1.9000000000000001 is
/// 1.9).
pub(crate) fn short_gamma(g: f64) -> String {
    trimmed(g, 6)
}

/// `v` with `digits` decimals, trailing zeros and a bare point dropped, and −0 as 0.
fn trimmed(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}

/// How an axis shows a quantity whose SI unit is `si`: values are drawn divided by
/// `divisor`, and the label names `unit`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct AxisScale {
    pub divisor: f64,
    pub unit: String,
}

impl AxisScale {
    /// The axis label `name / unit`.
    pub fn label(&self, name: &str) -> String {
        format!("{name} / {}", self.unit)
    }
}

/// The scale of an axis of `values` (in the SI unit `si`) in `units`: in reduced units
/// the run's own scale (`m g σ`, drive periods, σ); in SI, for J, s and m, the prefix
/// that puts the largest magnitude among the finite values in [1, 1000), so that ticks
/// read 120 nJ instead of 1.20e-7 J.
pub(crate) fn axis_scale(
    units: &crate::columns::Units,
    si: &'static str,
    values: impl IntoIterator<Item = f64>,
) -> AxisScale {
    if units.system() == crate::columns::UnitSystem::Reduced {
        return AxisScale {
            divisor: units.divisor(si),
            unit: units.unit(si).to_owned(),
        };
    }
    const PREFIXES: [(f64, &str); 7] = [
        (1e-12, "p"),
        (1e-9, "n"),
        (1e-6, "µ"),
        (1e-3, "m"),
        (1.0, ""),
        (1e3, "k"),
        (1e6, "M"),
    ];
    let top = values
        .into_iter()
        .filter(|v| v.is_finite())
        .map(f64::abs)
        .fold(0.0, f64::max);
    let prefixed = matches!(si, "J" | "s" | "m") && top > 0.0;
    let (divisor, prefix) = if prefixed {
        PREFIXES
            .iter()
            .rev()
            .find(|(p, _)| top >= *p)
            .copied()
            .unwrap_or(PREFIXES[0])
    } else {
        (1.0, "")
    };
    AxisScale {
        divisor,
        unit: format!("{prefix}{si}"),
    }
}

/// A tick label: three decimals at most, trailing zeros dropped.
pub(crate) fn tick(v: f64) -> String {
    trimmed(v, 3)
}

/// `root` below a title and smaller subtitle lines.
pub(crate) fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    subtitles: &[&str],
) -> std::result::Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let mut area = root.titled(title, (FONT, 24))?;
    for line in subtitles {
        area = area.titled(line, (FONT, 15).into_font().color(&RGBColor(70, 70, 70)))?;
    }
    Ok(area)
}

/// A legend box in the upper-left corner of a chart.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> DrawResult<DB> {
    chart
        .configure_series_labels()
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
}

pub(crate) const RED_LINE: RGBColor = RGBColor(200, 30, 30);
pub(crate) const SQUARE_LINE: RGBColor = RGBColor(30, 60, 200);
pub(crate) const HEXAGONAL_LINE: RGBColor = RGBColor(20, 140, 60);
/// Fill of the measurement windows on the time plot.
pub(crate) const WINDOW_FILL: RGBColor = RGBColor(225, 232, 245);

/// Colour of a particle on the snapshot, with its legend text.
pub const SNAPSHOT_COLOURS: [(&str, RGBColor); 4] = [
    ("square, lower layer", RGBColor(190, 20, 20)),
    ("square, upper layer", RGBColor(240, 140, 20)),
    ("hexagonal", RGBColor(20, 140, 60)),
    ("liquid", RGBColor(150, 150, 150)),
];

/// Height of the snapshot's legend strip below the chart, px.
const LEGEND_STRIP: u32 = 40;

struct SnapshotFigure<'a>(&'a AnalyzedFrame);

impl SnapshotFigure<'_> {
    /// Plot extent in units of σ: the region and half a sphere around it, so that no
    /// sphere reaches into the tick labels.
    fn extent(&self) -> ((f64, f64), (f64, f64)) {
        let sigma = self.0.frame.sigma;
        let pad = 0.6;
        match self.0.frame.region {
            crate::PlaneBox::Periodic { lx, ly } => {
                ((-pad, lx / sigma + pad), (-pad, ly / sigma + pad))
            }
            crate::PlaneBox::Disk { diameter } => {
                let r = 0.5 * diameter / sigma + pad;
                ((-r, r), (-r, r))
            }
        }
    }
}

impl Figure for SnapshotFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let ((x0, x1), (y0, y1)) = self.extent();
        let width = 900u32;
        (
            width,
            ((width - 75) as f64 * (y1 - y0) / (x1 - x0)) as u32 + 150 + LEGEND_STRIP,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (f, s) = (&self.0.frame, &self.0.structure);
        let ((x0, x1), (y0, y1)) = self.extent();
        // Adding 0.0 turns a −0.0 into 0.0.
        let title = format!(
            "t = {:.3} s, Γ = {}: square {:.1} %, A_c/A_p = {:.3}",
            f.time + 0.0,
            short_gamma(f.gamma),
            100.0 * s.summary.square_fraction + 0.0,
            s.summary.square_area_fraction + 0.0
        );
        let subtitle = format!(
            "the analysed frame of largest square area; {}",
            drive_phase_note(&[f.drive_phase])
        );
        let area = titled(root, &title, &[&subtitle])?;
        let (h, w) = (area.dim_in_pixel().1, area.dim_in_pixel().0);
        let (plot, strip) = area.split_vertically(h.saturating_sub(LEGEND_STRIP));
        let mut chart = ChartBuilder::on(&plot)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x / σ")
            .y_desc("y / σ")
            .label_style((FONT, 12))
            .draw()?;
        let width_px = chart.plotting_area().dim_in_pixel().0 as f64;
        let radius = ((0.5 / (x1 - x0) * width_px).round() as i32).max(1);
        let color = |i: usize| match (s.phase[i], s.layer[i]) {
            (Phase::Square, l) if l > 0 => SNAPSHOT_COLOURS[1].1,
            (Phase::Square, _) => SNAPSHOT_COLOURS[0].1,
            (Phase::Hexagonal, _) => SNAPSHOT_COLOURS[2].1,
            (Phase::Liquid, _) => SNAPSHOT_COLOURS[3].1,
        };
        chart.draw_series((0..f.len()).map(|i| {
            let p = f.region.wrap_point([f.positions[i][0], f.positions[i][1]]);
            Circle::new((p[0] / f.sigma, p[1] / f.sigma), radius, color(i).filled())
        }))?;
        // The legend, in its own strip below the axes: a disc and a name per colour.
        let step = (w as i32 - 120) / SNAPSHOT_COLOURS.len() as i32;
        for (k, (name, c)) in SNAPSHOT_COLOURS.iter().enumerate() {
            let x = 90 + k as i32 * step;
            let y = (LEGEND_STRIP / 2) as i32;
            strip.draw(&Circle::new((x, y), 7, c.filled()))?;
            strip.draw(&Text::new(*name, (x + 14, y - 8), (FONT, 15).into_font()))?;
        }
        Ok(())
    }
}

/// The particles of one frame seen from above, coloured by [`SNAPSHOT_COLOURS`] with a
/// legend below the axes: square phase red (lower layer) and orange (upper), hexagonal
/// green, liquid grey.
pub fn plot_snapshot(analyzed: &AnalyzedFrame, path: &Path) -> Result<()> {
    render(&SnapshotFigure(analyzed), path)
}

/// One line of a log–log figure: points (x, y) with optional ± bars on y; points with
/// y ≤ 0 or non-finite are left out (on a log axis they have no place).
#[derive(Debug, Clone)]
pub struct LogSeries {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Half-width of the bar at each point (same order as `points`), or empty.
    pub bars: Vec<f64>,
    /// Dashed line (a reference slope or a noise floor) instead of a solid one.
    pub dashed: bool,
}

struct LogLogFigure<'a> {
    legend: SeriesLabelPosition,
    title: &'a str,
    x_desc: &'a str,
    y_desc: &'a str,
    series: &'a [LogSeries],
}

pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(200, 30, 30),
    RGBColor(30, 60, 200),
    RGBColor(20, 140, 60),
    RGBColor(230, 140, 0),
    RGBColor(130, 40, 170),
    RGBColor(0, 150, 170),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
];

fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo.is_finite() {
        (lo / 1.5)..(hi * 1.5)
    } else {
        1e-6..1.0
    }
}

impl Figure for LogLogFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 620)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let ok = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0;
        let xs = log_range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
        );
        let ys = log_range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().filter(|p| ok(p)).map(|p| p.1)),
        );
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, (FONT, 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(xs.log_scale(), ys.clone().log_scale())?;
        chart
            .configure_mesh()
            .x_desc(self.x_desc)
            .y_desc(self.y_desc)
            .label_style((FONT, 15))
            .x_labels(8)
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .x_label_formatter(&|v| short_number(*v))
            .draw()?;
        for (k, s) in self.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let mut points: Vec<(f64, f64)> = s.points.iter().copied().filter(ok).collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            let style = color.stroke_width(2);
            if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(points.clone(), 8, 5, style))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            } else {
                chart
                    .draw_series(LineSeries::new(points.clone(), style))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
                chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
            }
            let (lo_y, hi_y) = (ys.start, ys.end);
            let bars = s.points.iter().zip(&s.bars).filter(|(p, _)| ok(p));
            chart.draw_series(bars.map(|(&(x, y), &b)| {
                let lo = (y - b).max(lo_y);
                let hi = (y + b).min(hi_y);
                PathElement::new(vec![(x, lo), (x, hi)], color.stroke_width(1))
            }))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .position(self.legend.clone())
            .draw()?;
        Ok(())
    }
}

/// A tick label on a log axis: plain for 1 … 10⁵, otherwise as a power of ten.
fn short_number(v: f64) -> String {
    if (1.0..1e5).contains(&v) {
        format!("{v:.0}")
    } else {
        format!("{v:.0e}")
    }
}

/// Where the legend of a log–log figure goes (the corner the lines leave empty).
pub use plotters::chart::SeriesLabelPosition as LegendCorner;

/// A log–log figure of several lines (error against cost, error against dt).
pub fn plot_loglog(
    legend: LegendCorner,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[LogSeries],
    path: &Path,
) -> Result<()> {
    render(
        &LogLogFigure {
            legend,
            title,
            x_desc,
            y_desc,
            series,
        },
        path,
    )
}

/// One particle count's points on the phase diagram: (swept value, Γ) of each run.
#[derive(Debug, Clone)]
pub struct PhaseSeries {
    pub label: String,
    pub nucleation: Vec<(f64, f64)>,
    pub melting: Vec<(f64, f64)>,
}

struct PhaseDiagramFigure<'a> {
    series: &'a [PhaseSeries],
    x_desc: &'a str,
}

/// The mean Γ at each distinct x, in x order (the line through several seeds).
fn means_by_x(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(f64, f64, usize)> = Vec::new();
    for (x, y) in sorted {
        match out.last_mut() {
            Some(last) if last.0 == x => {
                last.1 += y;
                last.2 += 1;
            }
            _ => out.push((x, y, 1)),
        }
    }
    out.into_iter().map(|(x, s, n)| (x, s / n as f64)).collect()
}

fn padded(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.1).max(lo.abs() * 0.05).max(1e-3);
    (lo - pad)..(hi + pad)
}

impl Figure for PhaseDiagramFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 620)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let all = || {
            self.series
                .iter()
                .flat_map(|s| s.nucleation.iter().chain(&s.melting))
        };
        let xs = padded(all().map(|p| p.0));
        let ys = padded(all().map(|p| p.1));
        // Room above the points for the legend.
        let ys = ys.start..(ys.end + 0.6 * (ys.end - ys.start));
        let mut chart = ChartBuilder::on(root)
            .caption("Square crystal: nucleation and melting Γ", (FONT, 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(xs, ys)?;
        chart
            .configure_mesh()
            .x_desc(self.x_desc)
            .y_desc("Γ")
            .label_style((FONT, 15))
            .draw()?;
        for (k, s) in self.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            if !s.nucleation.is_empty() {
                chart
                    .draw_series(LineSeries::new(
                        means_by_x(&s.nucleation),
                        color.stroke_width(2),
                    ))?
                    .label(format!("{}: nucleation", s.label))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
                chart.draw_series(
                    s.nucleation
                        .iter()
                        .map(|&p| Circle::new(p, 5, color.filled())),
                )?;
            }
            if !s.melting.is_empty() {
                chart
                    .draw_series(DashedLineSeries::new(
                        means_by_x(&s.melting),
                        8,
                        5,
                        color.stroke_width(2),
                    ))?
                    .label(format!("{}: melting", s.label))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 8, y), (x + 12, y), (x + 20, y)], color)
                    });
                chart.draw_series(
                    s.melting
                        .iter()
                        .map(|&p| TriangleMarker::new(p, 6, color.filled())),
                )?;
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        Ok(())
    }
}

/// Nucleation Γ (solid, circles) and melting Γ (dashed, triangles) against a swept
/// parameter, one colour per particle count; lines join the means over runs (seeds) at
/// each value.
pub fn plot_phase_diagram(series: &[PhaseSeries], x_desc: &str, path: &Path) -> Result<()> {
    render(&PhaseDiagramFigure { series, x_desc }, path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::columns::{Scales, Units};

    #[test]
    fn si_axes_take_the_prefix_that_makes_their_ticks_readable() {
        let j = axis_scale(&Units::Si, "J", [1.2e-7, 3.0e-8, f64::NAN]);
        assert_eq!((j.divisor, j.label("T_xy").as_str()), (1e-9, "T_xy / nJ"));
        let j = axis_scale(&Units::Si, "J", [2.5e-4]);
        assert_eq!(j.unit, "µJ");
        let s = axis_scale(&Units::Si, "s", [12.0, 61.9]);
        assert_eq!((s.divisor, s.unit.as_str()), (1.0, "s"));
        // Units without prefixes, and an axis with nothing finite, keep the SI unit.
        assert_eq!(axis_scale(&Units::Si, "m²", [1e-6]).unit, "m²");
        assert_eq!(axis_scale(&Units::Si, "J", [f64::NAN]).unit, "J");
    }

    #[test]
    fn reduced_axes_use_the_runs_scales() {
        let s = Scales {
            sigma: 1.5875e-3,
            mass: 1.64e-5,
            gravity: 9.81,
            period: 1.0 / 60.0,
        };
        let j = axis_scale(&Units::Reduced(s), "J", [1.2e-7]);
        assert_eq!(j.unit, "m g σ");
        assert_eq!(j.divisor, s.mass * s.gravity * s.sigma);
        assert_eq!(axis_scale(&Units::Reduced(s), "s", [1.0]).unit, "period");
    }

    #[test]
    fn ticks_drop_trailing_zeros() {
        assert_eq!(tick(120.0), "120");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(1.23456), "1.235");
        assert_eq!(tick(-0.0001), "0");
        assert_eq!(short_gamma(2.0), "2");
        assert_eq!(short_gamma(1.85), "1.85");
        assert_eq!(short_gamma(262.5), "262.5");
    }
}
