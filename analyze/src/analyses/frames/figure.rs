//! The `area_vs_time` figure: A_c/A_p and the phase fractions against time.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::TimePoint;
use crate::columns::Units;
use crate::error::Result;
use crate::plot::{
    AxisScale, DrawResult, FONT, Figure, HEXAGONAL_LINE, RED_LINE, SQUARE_LINE, WINDOW_FILL,
    axis_scale, drive_phase_note, range, render, short_gamma, titled,
};

/// One quantity of a timeline point.
type PointValue = dyn Fn(&TimePoint) -> f64;

/// The stretches of consecutive measured points of a timeline: (first, last) times.
pub fn measurement_windows(timeline: &[TimePoint]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut open = false;
    for p in timeline {
        match (p.measuring, open) {
            (true, true) => out.last_mut().expect("open").1 = p.time,
            (true, false) => out.push((p.time, p.time)),
            _ => {}
        }
        open = p.measuring;
    }
    out
}

struct TimelineFigure<'a> {
    points: &'a [TimePoint],
    /// The time axis: seconds with a readable prefix, or drive periods.
    time: AxisScale,
}

impl Figure for TimelineFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 620)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let points = self.points;
        let t = |time: f64| time / self.time.divisor;
        let phases: Vec<f64> = points.iter().map(|p| p.drive_phase).collect();
        let lines = [
            format!(
                "all {} frames, transients included; dashed: Γ changes; shaded: measurement windows",
                points.len()
            ),
            format!(
                "(the tables' frames by default); {}",
                drive_phase_note(&phases)
            ),
        ];
        let area = titled(root, "Square phase against time", &[&lines[0], &lines[1]])?;
        let x = range(points.iter().map(|p| t(p.time)), (0.0, 1.0));
        let top = points
            .iter()
            .flat_map(|p| {
                [
                    p.summary.square_area_fraction,
                    p.summary.square_fraction,
                    p.summary.hexagonal_fraction,
                ]
            })
            .filter(|v| v.is_finite())
            .fold(0.05, f64::max);
        // Room above the curves for the Γ labels and, below them, the legend.
        let y_top = 1.6 * top;
        let mut chart = ChartBuilder::on(&area)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x, 0.0..y_top)?;
        chart
            .configure_mesh()
            .x_desc(self.time.label("t"))
            .y_desc("fraction")
            .label_style((FONT, 15))
            .draw()?;
        chart
            .draw_series(
                measurement_windows(points).into_iter().map(|(a, b)| {
                    Rectangle::new([(t(a), 0.0), (t(b), y_top)], WINDOW_FILL.filled())
                }),
            )?
            .label("measurement window")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], WINDOW_FILL.filled()));
        let changes = super::gamma_changes(points);
        let grey = RGBColor(90, 90, 90);
        chart
            .draw_series(changes.iter().map(|&(time, _)| {
                plotters::element::DashedPathElement::new(
                    vec![(t(time), 0.0), (t(time), y_top)],
                    6,
                    4,
                    grey.stroke_width(1),
                )
            }))?
            .label("Γ change")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
        let label_y = 0.97 * y_top;
        let first = points.first().map(|p| (p.time, p.gamma));
        chart.draw_series(
            first
                .into_iter()
                .chain(changes.iter().copied())
                .map(|(time, g)| {
                    Text::new(
                        format!(" Γ = {}", short_gamma(g)),
                        (t(time), label_y),
                        (FONT, 13).into_font(),
                    )
                }),
        )?;
        let series: [(&str, RGBColor, &PointValue); 3] = [
            ("A_c / A_p", RED_LINE, &|p| p.summary.square_area_fraction),
            ("square fraction", SQUARE_LINE, &|p| {
                p.summary.square_fraction
            }),
            ("hexagonal fraction", HEXAGONAL_LINE, &|p| {
                p.summary.hexagonal_fraction
            }),
        ];
        for (name, color, get) in series {
            let line: Vec<(f64, f64)> = points.iter().map(|p| (t(p.time), get(p))).collect();
            chart
                .draw_series(LineSeries::new(line, color.stroke_width(2)))?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::Coordinate(10, 28))
            .draw()
    }
}

/// A_c/A_p, square and hexagonal fractions of every frame of the timeline against time
/// ([`super::Timeline`]: transients included), the measurement windows
/// shaded and each Γ change marked by a dashed vertical line labelled with the new Γ.
pub fn plot_timeline(timeline: &[TimePoint], units: &Units, path: &Path) -> Result<()> {
    render(&timeline_figure(timeline, units), path)
}

/// The figure of `timeline`, its time axis in `units`.
fn timeline_figure<'a>(timeline: &'a [TimePoint], units: &Units) -> TimelineFigure<'a> {
    TimelineFigure {
        points: timeline,
        time: axis_scale(units, "s", timeline.iter().map(|p| p.time)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::partial::full_disk::{full_after, names_in, scratch};
    use crate::phase::FrameSummary;
    use crate::plot::render_through;

    /// Two levels of 20 frames, a measurement window in each.
    fn timeline() -> Vec<TimePoint> {
        (0..40usize)
            .map(|k| {
                let square = (k * 2) as f64 / 100.0;
                TimePoint {
                    time: k as f64 * 0.02,
                    gamma: if k < 20 { 2.0 } else { 2.5 },
                    drive_phase: 0.0,
                    stage: Some((k / 20) as u32),
                    measuring: k % 20 >= 5,
                    summary: FrameSummary {
                        particles: 100,
                        square_count: k * 2,
                        hexagonal_count: 10,
                        liquid_count: 90 - k * 2,
                        square_fraction: square,
                        hexagonal_fraction: 0.1,
                        liquid_fraction: 0.9 - square,
                        plate_area: 1.0,
                        square_area: square,
                        square_area_fraction: square,
                        cluster_count: 1,
                        largest_cluster_size: k * 2,
                        largest_cluster_area: square,
                        mean_psi4: 0.5,
                        mean_psi6: 0.5,
                        temperature_all: None,
                        temperature_square: None,
                        temperature_liquid: None,
                    },
                }
            })
            .collect()
    }

    /// The time axis follows `--units`: seconds in SI, drive periods in reduced units
    /// (the run's period), the drawn times divided accordingly.
    #[test]
    fn the_time_axis_is_in_the_tables_units() {
        let points = timeline();
        let si = timeline_figure(&points, &Units::Si);
        assert_eq!(si.time.label("t"), "t / ms");
        assert_eq!(si.time.divisor, 1e-3);
        let scales = crate::columns::Scales {
            sigma: 1.5e-3,
            mass: 1.6e-5,
            gravity: 9.81,
            period: 1.0 / 60.0,
        };
        let reduced = timeline_figure(&points, &Units::Reduced(scales));
        assert_eq!(reduced.time.label("t"), "t / period");
        assert_eq!(reduced.time.divisor, 1.0 / 60.0);
    }

    #[test]
    fn a_figure_on_a_full_disk_is_named_and_leaves_no_file() {
        let dir = scratch("plot");
        let points = timeline();
        let figure = timeline_figure(&points, &Units::Si);
        for name in ["area_vs_time.png", "area_vs_time.svg"] {
            let path = dir.join(name);
            let before = names_in(&dir);
            let err = render_through(&figure, &path, full_after::<4096>)
                .unwrap_err()
                .to_string();
            assert!(
                err.contains("No space left on device") && err.contains(name),
                "{err}"
            );
            // Neither the figure nor its partial file is left.
            assert_eq!(names_in(&dir), before, "{name}");
            // With room it lands under its name, as plotters itself would write it.
            plot_timeline(&points, &Units::Si, &path).unwrap();
            let direct = dir.join(format!("direct-{name}"));
            if name.ends_with(".png") {
                let root = BitMapBackend::new(&direct, figure.size()).into_drawing_area();
                figure.draw(&root).unwrap();
                root.present().unwrap();
            } else {
                let root = SVGBackend::new(&direct, figure.size()).into_drawing_area();
                figure.draw(&root).unwrap();
                root.present().unwrap();
            }
            assert!(std::fs::read(&path).unwrap() == std::fs::read(&direct).unwrap());
            std::fs::remove_file(direct).unwrap();
        }
        assert_eq!(names_in(&dir), ["area_vs_time.png", "area_vs_time.svg"]);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
