//! The `profile` figure: the edge profiles of the levels that have a crystal of at
//! least [`MIN_SQUARE_PER_FRAME`] particles per frame inside its edge.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::columns::Units;
use crate::error::Result;
use crate::plot::{
    AxisScale, DrawResult, FONT, Figure, PALETTE, axis_scale, range, render, short_gamma, tick,
    titled,
};
use crate::profile::ProfileTable;

/// The fewest particles per frame inside the crystal edge (the profile's bins at negative
/// distance) for a level's profile to be drawn: below it the crystal side of the curves
/// is a handful of particles (the tables keep every level).
pub const MIN_SQUARE_PER_FRAME: f64 = 10.0;

/// Particles per frame inside the edge of `p`: its samples at negative distance over its
/// frames.
pub fn inside_per_frame(p: &ProfileTable) -> f64 {
    let inside: u64 = p
        .distance
        .iter()
        .zip(&p.count)
        .filter(|(d, _)| **d < 0.0)
        .map(|(_, n)| *n)
        .sum();
    if p.frames == 0 {
        0.0
    } else {
        inside as f64 / p.frames as f64
    }
}

/// The levels' profiles the figure draws: those with at least [`MIN_SQUARE_PER_FRAME`]
/// particles per frame inside the edge.
pub fn drawn(profiles: &[(usize, f64, ProfileTable)]) -> Vec<&(usize, f64, ProfileTable)> {
    profiles
        .iter()
        .filter(|(_, _, p)| inside_per_frame(p) >= MIN_SQUARE_PER_FRAME)
        .collect()
}

/// Why the figure is left out, if no level's profile is drawn.
pub fn left_out(profiles: &[(usize, f64, ProfileTable)]) -> Option<String> {
    if profiles.is_empty() {
        return Some("no level had a crystal edge (no square cluster with a boundary)".to_owned());
    }
    let most = profiles
        .iter()
        .map(|(_, _, p)| inside_per_frame(p))
        .fold(0.0, f64::max);
    drawn(profiles).is_empty().then(|| {
        format!(
            "no level had {MIN_SQUARE_PER_FRAME} particles per frame inside a crystal edge \
             (the most: {most:.1}); the profile table keeps every level"
        )
    })
}

/// The edge profiles of the levels that have one, one curve per level in each of four
/// panels: T_xy, T_z, local density, |ψ₄|.
struct ProfilesFigure<'a> {
    profiles: Vec<&'a (usize, f64, ProfileTable)>,
    subtitles: Vec<String>,
    /// The temperature axes: J with a readable prefix, or m g σ.
    temperature: AxisScale,
}

/// One panel: its axis label, how its values are drawn (divided by), and the values.
struct Panel {
    label: String,
    divisor: f64,
    values: fn(&ProfileTable) -> Vec<f64>,
}

impl Figure for ProfilesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 1250)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let lines: Vec<&str> = self.subtitles.iter().map(String::as_str).collect();
        let area = titled(root, "Edge profile per Γ level", &lines)?;
        let panels = area.split_evenly((3, 2));
        let populated = self.profiles.iter().flat_map(|(_, _, p)| {
            p.distance
                .iter()
                .zip(&p.count)
                .filter(|(_, n)| **n > 0)
                .map(|(d, _)| *d)
        });
        let x = range(populated, (-1.0, 1.0));
        for (k, (panel, q)) in panels.iter().zip(self.panels()).enumerate() {
            let y = range(
                self.profiles
                    .iter()
                    .flat_map(|(_, _, p)| (q.values)(p).into_iter().map(|v| v / q.divisor)),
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
                .y_desc(q.label.as_str())
                .y_label_formatter(&|v| tick(*v))
                .label_style((FONT, 13))
                .draw()?;
            for (n, (level, gamma, p)) in self.profiles.iter().copied().enumerate() {
                let color = PALETTE[n % PALETTE.len()];
                let points: Vec<(f64, f64)> = p
                    .distance
                    .iter()
                    .zip((q.values)(p))
                    .filter(|(_, y)| y.is_finite())
                    .map(|(&x, y)| (x, y / q.divisor))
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

impl ProfilesFigure<'_> {
    /// The panels, in drawing order: T_xy, T_z, local density, |ψ₄| and the samples per
    /// bin per frame (what each bin's mean rests on).
    fn panels(&self) -> Vec<Panel> {
        let t = &self.temperature;
        vec![
            Panel {
                label: t.label("T_xy"),
                divisor: t.divisor,
                values: |p| p.t_xy.clone(),
            },
            Panel {
                label: t.label("T_z"),
                divisor: t.divisor,
                values: |p| p.t_z.clone(),
            },
            Panel {
                label: "local ρ / packing fraction".to_owned(),
                divisor: 1.0,
                values: |p| p.density.clone(),
            },
            Panel {
                label: "|ψ₄|".to_owned(),
                divisor: 1.0,
                values: |p| p.psi4.clone(),
            },
            Panel {
                label: "particles per bin per frame".to_owned(),
                divisor: 1.0,
                values: |p| {
                    let frames = p.frames.max(1) as f64;
                    p.count.iter().map(|&n| n as f64 / frames).collect()
                },
            },
        ]
    }
}

/// The figure of `profiles` (level index, Γ, profile), the levels [`drawn`] only, its
/// temperatures in `units`; `subtitle` states the frames' drive phase.
fn profiles_figure<'a>(
    profiles: &'a [(usize, f64, ProfileTable)],
    subtitle: &str,
    units: &Units,
) -> ProfilesFigure<'a> {
    let shown = drawn(profiles);
    let temperature = axis_scale(
        units,
        "J",
        shown
            .iter()
            .flat_map(|(_, _, p)| p.t_xy.iter().chain(&p.t_z).copied()),
    );
    let mut subtitles = vec![subtitle.to_owned()];
    let hidden: Vec<String> = profiles
        .iter()
        .filter(|(_, _, p)| inside_per_frame(p) < MIN_SQUARE_PER_FRAME)
        .map(|(level, _, _)| level.to_string())
        .collect();
    if !hidden.is_empty() {
        subtitles.push(format!(
            "not drawn, fewer than {MIN_SQUARE_PER_FRAME} particles per frame inside the edge: level {}",
            hidden.join(", ")
        ));
    }
    ProfilesFigure {
        profiles: shown,
        subtitles,
        temperature,
    }
}

/// Temperatures T_xy and T_z, local density, |ψ₄| and samples per bin across the crystal
/// edge, one curve per drawn level in each panel, temperatures in `units`.
pub fn plot_profiles(
    profiles: &[(usize, f64, ProfileTable)],
    subtitle: &str,
    units: &Units,
    path: &Path,
) -> Result<()> {
    render(&profiles_figure(profiles, subtitle, units), path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::columns::Scales;

    /// A profile of `frames` frames with `inside` samples in its one bin inside the edge
    /// and 40 outside, temperatures about 1e-7 J.
    fn profile(frames: usize, inside: u64) -> ProfileTable {
        ProfileTable {
            distance: vec![-0.5, 0.5],
            count: vec![inside, 40 * frames as u64],
            t_xy: vec![0.8e-7, 1.2e-7],
            t_z: vec![0.5e-7, 0.9e-7],
            density: vec![0.9, 0.7],
            psi4: vec![0.8, 0.3],
            frames,
            skipped_frames: 0,
            out_of_range: 0,
        }
    }

    /// The quick run's case: at most one square particle in 3 frames is no crystal to
    /// profile; the figure is left out, saying why, and the table keeps the level.
    #[test]
    fn a_level_with_a_handful_of_square_particles_is_not_drawn() {
        let few = vec![(0, 2.0, profile(3, 1))];
        assert!(drawn(&few).is_empty());
        let reason = left_out(&few).expect("left out");
        assert!(
            reason.contains("10 particles per frame") && reason.contains("the most: 0.3"),
            "{reason}"
        );
        let mixed = vec![(0, 2.0, profile(3, 1)), (1, 2.2, profile(4, 120))];
        assert_eq!(inside_per_frame(&mixed[1].2), 30.0);
        assert_eq!(left_out(&mixed), None);
        let figure = profiles_figure(&mixed, "", &Units::Si);
        assert_eq!(figure.profiles.len(), 1);
        assert_eq!(figure.profiles[0].0, 1);
        assert!(
            figure.subtitles[1].ends_with("level 0"),
            "{:?}",
            figure.subtitles
        );
        assert_eq!(
            left_out(&[]).as_deref(),
            Some("no level had a crystal edge (no square cluster with a boundary)")
        );
    }

    /// The temperatures follow `--units` (readable SI prefixes, or m g σ), and a panel
    /// shows what each bin's mean rests on: its samples per frame.
    #[test]
    fn the_panels_carry_units_and_per_bin_counts() {
        let levels = vec![(1, 2.2, profile(4, 120))];
        let si = profiles_figure(&levels, "", &Units::Si);
        let labels: Vec<String> = si.panels().into_iter().map(|p| p.label).collect();
        assert_eq!(
            labels,
            [
                "T_xy / nJ",
                "T_z / nJ",
                "local ρ / packing fraction",
                "|ψ₄|",
                "particles per bin per frame"
            ]
        );
        let panels = si.panels();
        assert_eq!(panels[0].divisor, 1e-9);
        assert_eq!((panels[4].values)(&levels[0].2), [30.0, 40.0]);
        let s = Scales {
            sigma: 1.5875e-3,
            mass: 1.64e-5,
            gravity: 9.81,
            period: 1.0 / 60.0,
        };
        let reduced = profiles_figure(&levels, "", &Units::Reduced(s));
        let panels = reduced.panels();
        assert_eq!(panels[0].label, "T_xy / m g σ");
        assert_eq!(panels[0].divisor, s.mass * s.gravity * s.sigma);
    }
}
