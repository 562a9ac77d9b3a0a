//! Figures of a run analysis, PNG or SVG by the file extension: the square phase across
//! the Γ levels and against time, the edge profile, and a snapshot of one frame
//! coloured by phase.
//!
//! plotters is built without system font libraries, so text uses the bundled DejaVu
//! Sans (`assets/DejaVuSans.ttf`, Bitstream Vera licence, see the file next to it),
//! registered once as `sans-serif` before the first figure.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{Error, Result};
use crate::phase::{AnalyzedFrame, Phase};
use crate::pipeline::FrameRow;
use crate::profile::ProfileTable;
use crate::ramp::LevelSummary;

const FONT: &str = "sans-serif";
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

type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Something that can draw itself on any plotters backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

fn render(figure: &impl Figure, path: &Path) -> Result<()> {
    let fail = |reason: String| Error::Plot {
        path: path.to_owned(),
        reason,
    };
    register_font().map_err(fail)?;
    match path.extension().and_then(|e| e.to_str()) {
        Some("png") => {
            let root = BitMapBackend::new(path, figure.size()).into_drawing_area();
            figure.draw(&root).map_err(|e| fail(e.to_string()))?;
            root.present().map_err(|e| fail(e.to_string()))
        }
        Some("svg") => {
            let root = SVGBackend::new(path, figure.size()).into_drawing_area();
            figure.draw(&root).map_err(|e| fail(e.to_string()))?;
            root.present().map_err(|e| fail(e.to_string()))
        }
        _ => Err(Error::OutputFormat {
            path: path.to_owned(),
            allowed: "`.png`, `.svg`",
        }),
    }
}

/// Padded range of finite values; `fallback` when there are none.
fn range(values: impl Iterator<Item = f64>, fallback: (f64, f64)) -> std::ops::Range<f64> {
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

/// (mean, standard error) of one quantity of a level.
type MeanOf = dyn Fn(&LevelSummary) -> (f64, f64);

struct LevelsFigure<'a>(&'a [LevelSummary]);

impl Figure for LevelsFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let levels = self.0;
        let x = range(levels.iter().map(|l| l.gamma), (0.0, 1.0));
        let top = levels
            .iter()
            .flat_map(|l| {
                [
                    l.square_area_fraction.mean + l.square_area_fraction.std_error.max(0.0),
                    l.square_fraction.mean,
                    l.hexagonal_fraction.mean,
                ]
            })
            .filter(|v| v.is_finite())
            .fold(0.05, f64::max);
        let mut chart = ChartBuilder::on(root)
            .caption("Square phase across Γ levels", (FONT, 24))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x, 0.0..1.1 * top)?;
        chart
            .configure_mesh()
            .x_desc("Γ")
            .y_desc("fraction")
            .label_style((FONT, 15))
            .draw()?;
        let series: [(&str, RGBColor, &MeanOf); 3] = [
            ("A_c / A_p", RGBColor(200, 30, 30), &|l| {
                (
                    l.square_area_fraction.mean,
                    l.square_area_fraction.std_error,
                )
            }),
            ("square fraction", RGBColor(30, 60, 200), &|l| {
                (l.square_fraction.mean, l.square_fraction.std_error)
            }),
            ("hexagonal fraction", RGBColor(20, 140, 60), &|l| {
                (l.hexagonal_fraction.mean, l.hexagonal_fraction.std_error)
            }),
        ];
        for (name, color, get) in series {
            let points: Vec<(f64, f64)> = levels.iter().map(|l| (l.gamma, get(l).0)).collect();
            chart
                .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
            chart.draw_series(levels.iter().filter_map(|l| {
                let (m, se) = get(l);
                se.is_finite()
                    .then(|| PathElement::new(vec![(l.gamma, m - se), (l.gamma, m + se)], color))
            }))?;
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        Ok(())
    }
}

/// One quantity of a frame row.
type FrameValue = dyn Fn(&FrameRow) -> f64;

struct FramesFigure<'a>(&'a [FrameRow]);

impl Figure for FramesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let rows = self.0;
        let x = range(rows.iter().map(|r| r.time), (0.0, 1.0));
        let top = rows
            .iter()
            .flat_map(|r| {
                [
                    r.summary.square_area_fraction,
                    r.summary.square_fraction,
                    r.summary.hexagonal_fraction,
                ]
            })
            .filter(|v| v.is_finite())
            .fold(0.05, f64::max);
        let mut chart = ChartBuilder::on(root)
            .caption("Square phase against time", (FONT, 24))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x, 0.0..1.1 * top)?;
        chart
            .configure_mesh()
            .x_desc("t / s")
            .y_desc("fraction")
            .label_style((FONT, 15))
            .draw()?;
        let series: [(&str, RGBColor, &FrameValue); 3] = [
            ("A_c / A_p", RGBColor(200, 30, 30), &|r| {
                r.summary.square_area_fraction
            }),
            ("square fraction", RGBColor(30, 60, 200), &|r| {
                r.summary.square_fraction
            }),
            ("hexagonal fraction", RGBColor(20, 140, 60), &|r| {
                r.summary.hexagonal_fraction
            }),
        ];
        for (name, color, get) in series {
            // A line per level, so that the gaps between measurement windows stay gaps.
            let mut start = 0;
            while start < rows.len() {
                let level = rows[start].level;
                let end = start
                    + rows[start..]
                        .iter()
                        .take_while(|r| r.level == level)
                        .count();
                let points: Vec<(f64, f64)> =
                    rows[start..end].iter().map(|r| (r.time, get(r))).collect();
                let drawn = chart.draw_series(LineSeries::new(points, color.stroke_width(2)))?;
                if start == 0 {
                    drawn.label(name).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                }
                start = end;
            }
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        Ok(())
    }
}

struct ProfileFigure<'a>(&'a ProfileTable, &'a str);

impl Figure for ProfileFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let p = self.0;
        let root = root.titled(self.1, (FONT, 24))?;
        let (upper, lower) = root.split_vertically(400);
        let populated = p
            .distance
            .iter()
            .zip(&p.count)
            .filter(|(_, n)| **n > 0)
            .map(|(d, _)| *d);
        let x = range(populated, (-1.0, 1.0));
        let lines = |chart: &mut ChartContext<
            '_,
            DB,
            Cartesian2d<
                plotters::coord::types::RangedCoordf64,
                plotters::coord::types::RangedCoordf64,
            >,
        >,
                     ys: &[f64],
                     name: &str,
                     color: RGBColor|
         -> DrawResult<DB> {
            let points: Vec<(f64, f64)> = p
                .distance
                .iter()
                .zip(ys)
                .filter(|(_, y)| y.is_finite())
                .map(|(&x, &y)| (x, y))
                .collect();
            chart
                .draw_series(points.iter().map(|&q| Circle::new(q, 3, color.filled())))?
                .label(name.to_owned())
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
            Ok(())
        };
        let mut t = ChartBuilder::on(&upper)
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(
                x.clone(),
                range(p.t_xy.iter().chain(&p.t_z).copied(), (0.0, 1.0)),
            )?;
        t.configure_mesh()
            .x_desc("signed distance to the crystal edge / σ")
            .y_desc("temperature (run units, J for SI)")
            .y_label_formatter(&|v| format!("{v:.2e}"))
            .label_style((FONT, 14))
            .draw()?;
        lines(&mut t, &p.t_xy, "T_xy", RGBColor(200, 30, 30))?;
        lines(&mut t, &p.t_z, "T_z", RGBColor(30, 60, 200))?;
        t.configure_series_labels()
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        let mut d = ChartBuilder::on(&lower)
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(
                x,
                range(p.density.iter().chain(&p.psi4).copied(), (0.0, 1.0)),
            )?;
        d.configure_mesh()
            .x_desc("signed distance to the crystal edge / σ")
            .y_desc("ρ_local, |ψ₄|")
            .label_style((FONT, 14))
            .draw()?;
        lines(&mut d, &p.density, "local ρ", RGBColor(20, 140, 60))?;
        lines(&mut d, &p.psi4, "|ψ₄|", RGBColor(120, 60, 160))?;
        d.configure_series_labels()
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    }
}

struct SnapshotFigure<'a>(&'a AnalyzedFrame);

impl SnapshotFigure<'_> {
    /// Plot extent in units of σ.
    fn extent(&self) -> ((f64, f64), (f64, f64)) {
        let sigma = self.0.frame.sigma;
        match self.0.frame.region {
            crate::PlaneBox::Periodic { lx, ly } => ((0.0, lx / sigma), (0.0, ly / sigma)),
            crate::PlaneBox::Disk { diameter } => {
                let r = 0.5 * diameter / sigma;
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
            ((width - 75) as f64 * (y1 - y0) / (x1 - x0)) as u32 + 125,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (f, s) = (&self.0.frame, &self.0.structure);
        let ((x0, x1), (y0, y1)) = self.extent();
        let caption = format!(
            "t = {:.3} s, Γ = {:.3}: square {:.1} %, A_c/A_p = {:.3}",
            f.time,
            f.gamma,
            100.0 * s.summary.square_fraction,
            s.summary.square_area_fraction
        );
        let mut chart = ChartBuilder::on(root)
            .caption(caption, (FONT, 20))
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
            (Phase::Square, l) if l > 0 => RGBColor(240, 140, 20),
            (Phase::Square, _) => RGBColor(190, 20, 20),
            (Phase::Hexagonal, _) => RGBColor(20, 140, 60),
            (Phase::Liquid, _) => RGBColor(150, 150, 150),
        };
        chart.draw_series((0..f.len()).map(|i| {
            let p = f.region.wrap_point([f.positions[i][0], f.positions[i][1]]);
            Circle::new((p[0] / f.sigma, p[1] / f.sigma), radius, color(i).filled())
        }))?;
        Ok(())
    }
}

/// A_c/A_p, square and hexagonal fractions against Γ, with standard-error bars.
pub fn plot_levels(levels: &[LevelSummary], path: &Path) -> Result<()> {
    render(&LevelsFigure(levels), path)
}

/// A_c/A_p, square and hexagonal fractions of every analysed frame against time, one
/// line per level.
pub fn plot_frames(rows: &[FrameRow], path: &Path) -> Result<()> {
    render(&FramesFigure(rows), path)
}

/// Temperatures (top), local density and |ψ₄| (bottom) across the crystal edge.
pub fn plot_profile(profile: &ProfileTable, title: &str, path: &Path) -> Result<()> {
    render(&ProfileFigure(profile, title), path)
}

/// The particles of one frame seen from above: square phase red (lower layer) and
/// orange (upper), hexagonal green, liquid grey.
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

const PALETTE: [RGBColor; 8] = [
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
