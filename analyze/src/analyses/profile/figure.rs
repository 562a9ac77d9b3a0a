//! The `profile` figure: the edge profiles of the levels that have one.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::Result;
use crate::plot::{DrawResult, FONT, Figure, PALETTE, range, render, short_gamma, titled};
use crate::profile::ProfileTable;

/// The edge profiles of the levels that have one, one curve per level in each of four
/// panels: T_xy, T_z, local density, |ψ₄|.
struct ProfilesFigure<'a> {
    profiles: &'a [(usize, f64, ProfileTable)],
    subtitle: &'a str,
}

/// One binned quantity of an edge profile.
type BinValues = dyn Fn(&ProfileTable) -> &[f64];

impl Figure for ProfilesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let area = titled(root, "Edge profile per Γ level", &[self.subtitle])?;
        let panels = area.split_evenly((2, 2));
        let populated = self.profiles.iter().flat_map(|(_, _, p)| {
            p.distance
                .iter()
                .zip(&p.count)
                .filter(|(_, n)| **n > 0)
                .map(|(d, _)| *d)
        });
        let x = range(populated, (-1.0, 1.0));
        let quantities: [(&str, &BinValues, bool); 4] = [
            ("T_xy / J", &|p| &p.t_xy, true),
            ("T_z / J", &|p| &p.t_z, true),
            ("local ρ / packing fraction", &|p| &p.density, false),
            ("|ψ₄|", &|p| &p.psi4, false),
        ];
        for (k, (panel, (name, get, exponent))) in panels.iter().zip(quantities).enumerate() {
            let y = range(
                self.profiles
                    .iter()
                    .flat_map(|(_, _, p)| get(p).iter().copied()),
                (0.0, 1.0),
            );
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(80)
                .build_cartesian_2d(x.clone(), y)?;
            chart
                .configure_mesh()
                .x_desc("signed distance to the crystal edge / σ (negative inside)")
                .y_desc(name)
                .y_label_formatter(&|v| {
                    if exponent {
                        format!("{v:.2e}")
                    } else {
                        format!("{v:.2}")
                    }
                })
                .label_style((FONT, 13))
                .draw()?;
            for (n, (level, gamma, p)) in self.profiles.iter().enumerate() {
                let color = PALETTE[n % PALETTE.len()];
                let points: Vec<(f64, f64)> = p
                    .distance
                    .iter()
                    .zip(get(p))
                    .filter(|(_, y)| y.is_finite())
                    .map(|(&x, &y)| (x, y))
                    .collect();
                let drawn = chart.draw_series(LineSeries::new(points, color.stroke_width(2)))?;
                if k == 0 {
                    let label = format!("level {level}, Γ = {}", short_gamma(*gamma));
                    drawn.label(label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                }
            }
            if k == 0 {
                chart
                    .configure_series_labels()
                    .label_font((FONT, 13))
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::UpperLeft)
                    .draw()?;
            }
        }
        Ok(())
    }
}

/// Temperatures T_xy and T_z, local density and |ψ₄| across the crystal edge, one curve
/// per level (level index, Γ) in each of four panels; `subtitle` states the frames'
/// drive phase.
pub fn plot_profiles(
    profiles: &[(usize, f64, ProfileTable)],
    subtitle: &str,
    path: &Path,
) -> Result<()> {
    render(&ProfilesFigure { profiles, subtitle }, path)
}
