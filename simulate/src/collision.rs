//! Isolated collisions with a scene's contact laws and time step: a head-on pair
//! collision and a sphere hitting a static plate, with no gravity, measured from the
//! trajectory and compared with the analytic linear spring-dashpot (docs/physics.md §2).
//!
//! Where a contact starts and ends within a time step moves the discrete result: the
//! dashpot force jumps from −γ_n m_eff v_n to zero when the overlap closes, so the last
//! step of a contact changes the rebound speed by up to about γ_n dt depending on that
//! phase. [`sweep`] therefore measures a collision at evenly spread sub-step phases of
//! the first touch (cell centres, so that no contact ends exactly on a step, where
//! round-off alone decides on which side of the jump the last step falls) and reports
//! the worst and the mean error over the phases.

use crate::engine::{Start, State, Unstable, build};
use crate::scene::{Boundary, Scene};

/// The partner of a collision.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Partner {
    /// Two equal spheres head-on (m_eff = m/2), the pair contact law.
    Pair,
    /// One sphere on the static bottom plate (m_eff = m), the plate contact law.
    Plate,
}

impl Partner {
    pub fn name(self) -> &'static str {
        match self {
            Partner::Pair => "pair",
            Partner::Plate => "wall",
        }
    }
}

/// What one collision measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// Ratio of the normal speeds after and before.
    pub restitution: f64,
    /// Time between the first and the last moment of overlap (linear interpolation
    /// between steps), s.
    pub contact_time: f64,
}

/// Relative approach speed of the measured collisions, m/s (a linear contact's
/// restitution and duration do not depend on it; a Hertz contact's are compared with
/// its own at this speed).
pub const IMPACT_SPEED: f64 = 0.1;

/// Time at which a sampled quantity crosses `level`, by linear interpolation between
/// the two samples that straddle it, searching from index `from`.
pub fn crossing(times: &[f64], values: &[f64], level: f64, from: usize) -> Option<(f64, usize)> {
    (from.max(1)..values.len()).find_map(|k| {
        let (a, b) = (values[k - 1] - level, values[k] - level);
        (a == 0.0 || a.signum() != b.signum()).then(|| {
            let f = a / (a - b);
            (times[k - 1] + f * (times[k] - times[k - 1]), k)
        })
    })
}

/// `scene` reduced to `count` spheres in an empty periodic box, with no gravity and no
/// drive: only its particles, contact laws and time step are kept.
fn isolated_scene(scene: &Scene, count: usize) -> Scene {
    let mut s = scene.clone();
    let side = 20.0 * s.diameter + 4.0 * s.skin;
    s.count = count;
    // Two spheres of σ unless the caller sizes them.
    s.diameters = Vec::new();
    s.gravity = 0.0;
    s.boundary = Boundary::Periodic { lx: side, ly: side };
    s.plate_area = side * side;
    s.side_wall = None;
    s
}

fn blank(n: usize, spins: bool) -> State {
    let z = vec![0.0; n];
    let w = if spins { z.clone() } else { Vec::new() };
    State {
        x: z.clone(),
        y: z.clone(),
        z: z.clone(),
        vx: z.clone(),
        vy: z.clone(),
        vz: z,
        wx: w.clone(),
        wy: w.clone(),
        wz: w,
    }
}

/// One collision of `partner` with the laws and dt of `scene`; the first touch falls
/// `offset` (in steps, 0 ≤ offset < 1) after a step.
pub fn collide(scene: &Scene, partner: Partner, offset: f64) -> Result<Collision, Unstable> {
    collide_at(scene, partner, offset, IMPACT_SPEED)
}

/// [`collide`] at relative normal speed `u` (m/s).
pub fn collide_at(
    scene: &Scene,
    partner: Partner,
    offset: f64,
    u: f64,
) -> Result<Collision, Unstable> {
    collide_unequal(scene, partner, offset, u, None)
}

/// [`collide_at`] between spheres of diameters `sizes` (m; the second is unused for a
/// plate), which are given per-particle diameters as in a polydisperse layer, with
/// masses following at the scene's material density; `None` is two spheres of σ
/// with the monodisperse stages. The pair meets head-on in its centre-of-mass frame.
pub fn collide_unequal(
    scene: &Scene,
    partner: Partner,
    offset: f64,
    u: f64,
    sizes: Option<[f64; 2]>,
) -> Result<Collision, Unstable> {
    let law = match partner {
        Partner::Pair => scene.pair,
        Partner::Plate => scene.plates,
    };
    let count = match partner {
        Partner::Pair => 2,
        Partner::Plate => 1,
    };
    let mut s = isolated_scene(scene, count);
    let sigma = s.diameter;
    let d = sizes.unwrap_or([sigma; 2]);
    if let Some(d) = sizes {
        s.diameters = d[..count].to_vec();
    }
    // The contact distance, and the share of the approach speed each partner has.
    let (contact, reach) = match partner {
        Partner::Pair => (0.5 * (d[0] + d[1]), d[0] + d[1]),
        Partner::Plate => (0.5 * d[0], d[0]),
    };
    let cube = |x: f64| x * x * x;
    let (m0, m1) = (cube(d[0] / sigma), cube(d[1] / sigma));
    let (share0, share1) = if sizes.is_some() {
        (m1 / (m0 + m1), m0 / (m0 + m1))
    } else {
        (0.5, 0.5)
    };
    // First touch after two contact times, separation after one more; follow four.
    let touch = 2.0 * law.contact_time + offset * s.dt;
    let steps = ((6.0 * law.contact_time) / s.dt).ceil() as u64 + 2;
    let mut st = blank(count, s.has_spins());
    let (mid, zc) = (0.5 * (20.0 * sigma + 4.0 * s.skin), 0.5 * s.gap);
    let gap0 = u * touch;
    match partner {
        Partner::Pair => {
            st.x = vec![
                mid - (reach / 2.0 + gap0) / 2.0,
                mid + (reach / 2.0 + gap0) / 2.0,
            ];
            st.y = vec![mid, mid];
            st.z = vec![zc, zc];
            st.vx = vec![u * share0, -u * share1];
        }
        Partner::Plate => {
            st.x = vec![mid];
            st.y = vec![mid];
            st.z = vec![reach / 2.0 + gap0];
            st.vz = vec![-u];
        }
    }
    let mut e = build(
        &s,
        Start::Fresh {
            state: &st,
            step: 0,
        },
        0.0,
    )?;
    let separation = |st: &State| match partner {
        Partner::Pair => st.x[1] - st.x[0],
        Partner::Plate => st.z[0] + contact,
    };
    let mut t = Vec::with_capacity(steps as usize + 1);
    let mut gaps = Vec::with_capacity(steps as usize + 1);
    t.push(0.0);
    gaps.push(separation(&st));
    for _ in 0..steps {
        e.advance(1)?;
        t.push(e.time());
        gaps.push(separation(&e.state()));
    }
    // NaN when the contact did not close within the followed time (it cannot for a
    // valid scene: the spheres are set to meet after two contact times).
    let level = match partner {
        Partner::Pair => contact,
        Partner::Plate => 2.0 * contact,
    };
    let (t_in, k) = crossing(&t, &gaps, level, 1).unwrap_or((f64::NAN, usize::MAX - 1));
    let (t_out, _) = crossing(&t, &gaps, level, k + 1).unwrap_or((f64::NAN, 0));
    let end = e.state();
    let restitution = match partner {
        Partner::Pair => (end.vx[1] - end.vx[0]) / u,
        Partner::Plate => end.vz[0] / u,
    };
    Ok(Collision {
        restitution,
        contact_time: t_out - t_in,
    })
}

/// Collisions of one partner over evenly spread phases of the first touch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sweep {
    pub partner: Partner,
    pub phases: usize,
    /// Analytic restitution and contact time of the law.
    pub analytic_restitution: f64,
    pub analytic_contact_time: f64,
    /// Mean over the phases of the measured restitution and contact time.
    pub mean_restitution: f64,
    pub mean_contact_time: f64,
    /// Largest |e − e₀|/e₀ and |t_c − t₀|/t₀ over the phases.
    pub worst_restitution_error: f64,
    pub worst_contact_time_error: f64,
    /// Smallest and largest measured restitution over the phases.
    pub min_restitution: f64,
    pub max_restitution: f64,
}

impl Sweep {
    /// Mean relative restitution error over the phases, (ē − e₀)/e₀ (signed).
    pub fn mean_restitution_error(&self) -> f64 {
        (self.mean_restitution - self.analytic_restitution) / self.analytic_restitution
    }
}

/// [`collide`] at `phases` sub-step phases (k + ½)/phases of the first touch.
pub fn sweep(scene: &Scene, partner: Partner, phases: usize) -> Result<Sweep, Unstable> {
    let law = match partner {
        Partner::Pair => scene.pair,
        Partner::Plate => scene.plates,
    };
    let (e0, t0) = law.impact(IMPACT_SPEED).unwrap_or((f64::NAN, f64::NAN));
    let mut out = Sweep {
        partner,
        phases,
        analytic_restitution: e0,
        analytic_contact_time: t0,
        mean_restitution: 0.0,
        mean_contact_time: 0.0,
        worst_restitution_error: 0.0,
        worst_contact_time_error: 0.0,
        min_restitution: f64::INFINITY,
        max_restitution: f64::NEG_INFINITY,
    };
    for k in 0..phases {
        let c = collide(scene, partner, (k as f64 + 0.5) / phases as f64)?;
        out.mean_restitution += c.restitution / phases as f64;
        out.mean_contact_time += c.contact_time / phases as f64;
        out.worst_restitution_error = out
            .worst_restitution_error
            .max(((c.restitution - e0) / e0).abs());
        out.worst_contact_time_error = out
            .worst_contact_time_error
            .max(((c.contact_time - t0) / t0).abs());
        out.min_restitution = out.min_restitution.min(c.restitution);
        out.max_restitution = out.max_restitution.max(c.restitution);
    }
    Ok(out)
}
