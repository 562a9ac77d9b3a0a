//! The `area_vs_gamma` figure: A_c/A_p and the phase fractions against Γ.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::Result;
use crate::plot::{
    DrawResult, FONT, Figure, HEXAGONAL_LINE, RED_LINE, SQUARE_LINE, drive_phase_note, legend,
    range, render, short_angle, titled,
};
use crate::ramp::LevelSummary;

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
        let phases: Vec<f64> = levels.iter().map(|l| l.drive_phase).collect();
        let within = levels
            .iter()
            .map(|l| l.drive_phase_spread)
            .fold(0.0, f64::max);
        let subtitle = format!(
            "level means; levels' first {}; within a level up to {} rad",
            drive_phase_note(&phases),
            short_angle(within)
        );
        let area = titled(root, "Square phase across Γ levels", &[&subtitle])?;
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
        let mut chart = ChartBuilder::on(&area)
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
            ("A_c / A_p", RED_LINE, &|l| {
                (
                    l.square_area_fraction.mean,
                    l.square_area_fraction.std_error,
                )
            }),
            ("square fraction", SQUARE_LINE, &|l| {
                (l.square_fraction.mean, l.square_fraction.std_error)
            }),
            ("hexagonal fraction", HEXAGONAL_LINE, &|l| {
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
        legend(&mut chart)
    }
}

/// A_c/A_p, square and hexagonal fractions against Γ, with standard-error bars; the
/// subtitle states the levels' drive phases.
pub fn plot_levels(levels: &[LevelSummary], path: &Path) -> Result<()> {
    render(&LevelsFigure(levels), path)
}
