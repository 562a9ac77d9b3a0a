//! LAMMPS as a second integrator of the same run: `studies lammps deck` writes, from one
//! of our archives, the initial state and protocol for `studies/lammps/in.from_state`;
//! `studies lammps import` turns the LAMMPS dump back into an archive of ours, so that the
//! same analyzer classifies both codes; `studies lammps forces` compares the two codes'
//! forces at step 0, which says that the deck is the same model.
//!
//! **The frame.** The deck integrates in the frame of the plates: they are static walls at
//! z' = 0 and z' = h, and every particle feels the body force −m (g + z̈_p(t)) with
//! z_p(t) = A sin(ωt + φ) our bottom plate. That is the same dynamics exactly (the plates
//! move together and the box is periodic in x and y), and it lets the deck follow our
//! plate's phase and switch Γ where we do, which `fix wall/gran … wiggle` cannot (it
//! moves the walls as A(1 − cos ωt) from the step it is defined at, so a wall defined at
//! the switch starts at rest at the bottom). So z' = z − z_p(t), v'_z = v_z − ż_p(t);
//! when Γ changes at step n, ż_p jumps by (A₂ − A₁) ω cos(ωt_n + φ) and the deck adds the
//! opposite to every particle's v'_z, as our plates' velocity jump does to the relative
//! velocities of their contacts.
//!
//! **What it covers.** The laws LAMMPS's `gran/hooke` and `wall/gran hooke` implement
//! as we do (docs/physics.md §2): a linear spring-dashpot with γ_n on the effective mass,
//! unclamped, with Coulomb-capped viscous friction or none, no rolling resistance, in a
//! periodic box. Anything else is refused with the reason.
//!
//! **The schedule.** Our Γ changes and frames happen at the steps our archive records;
//! the deck runs to each Γ change, applies the velocity jump, and dumps at every frame
//! step of ours (the dump's step schedule is written into the deck, so the importer finds
//! a snapshot for every frame of the template or refuses).

use std::fmt::Write as _;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

use anyhow::{Context, Result, bail, ensure};
use schemas::{
    ArchiveReader, ArchiveWriter, EventKind, Message, ParticleFrame32, RunMetadata, WriterOptions,
};
use simulate::scene::{Boundary, Damping, Elastic, Rolling, Scene, Tangential};

/// What the deck needs of the template archive: its scene, its Γ changes and its frames.
pub struct Template {
    pub scene: Scene,
    /// Γ of the first stage.
    pub gamma0: f64,
    /// (step after which Γ changes, the new Γ), in order.
    pub changes: Vec<(u64, f64)>,
    /// Steps of the template's frames.
    pub frame_steps: Vec<u64>,
    /// The run's last step.
    pub end_step: u64,
}

/// Reads the template archive: it must hold a finished run of a law the deck covers.
pub fn template(archive: &Path) -> Result<Template> {
    let reader = ArchiveReader::open(archive)
        .with_context(|| format!("cannot open the template archive {}", archive.display()))?;
    let meta = reader.run_metadata()?;
    let scene: Scene = serde_json::from_str(&meta.scene_json).with_context(|| {
        format!(
            "{}: its scene_json is not a scene of this version",
            archive.display()
        )
    })?;
    covered(&scene)
        .with_context(|| format!("{}: not a scene the LAMMPS deck covers", archive.display()))?;
    let mut gamma0 = None;
    let mut changes = Vec::new();
    let mut frame_steps = Vec::new();
    let mut end_step = None;
    for m in reader.messages()? {
        match m? {
            Message::Event(e) => match e.event_kind() {
                Some(EventKind::RunStarted) => gamma0 = Some(e.gamma),
                Some(EventKind::GammaChanged) => changes.push((e.step, e.gamma)),
                Some(EventKind::RunFinished) => end_step = Some(e.step),
                Some(EventKind::Resumed) => {
                    bail!(
                        "{}: a continuation; give the chain's first archive of an uninterrupted run",
                        archive.display()
                    )
                }
                _ => {}
            },
            Message::Frame32(f) => frame_steps.push(f.step),
            Message::Frame64(f) => frame_steps.push(f.step),
            _ => {}
        }
    }
    let gamma0 = gamma0.with_context(|| format!("{}: no run_started event", archive.display()))?;
    let end_step = end_step.with_context(|| {
        format!(
            "{}: the run did not finish (no run_finished event)",
            archive.display()
        )
    })?;
    Ok(Template {
        scene,
        gamma0,
        changes,
        frame_steps,
        end_step,
    })
}

/// Whether LAMMPS's `gran/hooke` and `wall/gran hooke` compute this scene's forces.
pub fn covered(scene: &Scene) -> Result<()> {
    ensure!(
        matches!(scene.boundary, Boundary::Periodic { .. }),
        "a circular side wall (the deck has a periodic box only)"
    );
    for (who, law) in [("pair", &scene.pair), ("plates", &scene.plates)] {
        ensure!(
            law.elastic.part() == Elastic::Linear && law.damping.part() == Damping::Viscous,
            "{who}: contact.normal = \"{}\" with damping \"{}\" (gran/hooke is a linear spring with viscous damping)",
            law.elastic.part().name(),
            law.damping.part().name()
        );
        ensure!(
            law.rolling.part() == Rolling::None,
            "{who}: rolling resistance (gran/hooke has none)"
        );
    }
    ensure!(
        !scene.no_attraction,
        "contact.no_attraction = true (gran/hooke does not clamp the normal force)"
    );
    ensure!(
        matches!(
            scene.tangential,
            Tangential::CoulombViscous | Tangential::None
        ),
        "contact.tangential = \"spring\" (the deck uses history-free gran/hooke)"
    );
    Ok(())
}

/// Plate position, velocity and acceleration at step `step` under amplitude `a`.
fn plate(scene: &Scene, a: f64, step: u64) -> (f64, f64, f64) {
    let arg = scene.omega * (step as f64 * scene.dt) + scene.phase;
    let (s, c) = arg.sin_cos();
    (
        a * s,
        a * scene.omega * c,
        -a * scene.omega * scene.omega * s,
    )
}

/// A particle state in id order, in the plates' frame (z' = z − z_p, v'_z = v_z − ż_p).
struct FrameState {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    v: [Vec<f64>; 3],
    /// Empty without spins.
    w: [Vec<f64>; 3],
}

/// The LAMMPS data file of a state (atom style sphere).
fn data_file(s: &Scene, what: &str, st: &FrameState) -> String {
    let Boundary::Periodic { lx, ly } = s.boundary else {
        unreachable!("checked by covered()")
    };
    let n = st.x.len();
    let mut data = String::new();
    let _ = writeln!(
        data,
        "vlayer state: {what}, in the plates' frame (z' = z - z_p, v'_z = v_z - v_p)\n\n{n} atoms\n1 atom types\n\n0 {lx:.17e} xlo xhi\n0 {ly:.17e} ylo yhi\n{:.17e} {:.17e} zlo zhi\n\nAtoms # sphere\n",
        -s.diameter,
        s.gap + s.diameter
    );
    for i in 0..n {
        let _ = writeln!(
            data,
            "{} 1 {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
            i + 1,
            s.diameter,
            s.material_density,
            st.x[i].rem_euclid(lx),
            st.y[i].rem_euclid(ly),
            st.z[i]
        );
    }
    data.push_str("\nVelocities\n\n");
    let spin = |d: usize, i: usize| st.w[d].get(i).copied().unwrap_or(0.0);
    for i in 0..n {
        let _ = writeln!(
            data,
            "{} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
            i + 1,
            st.v[0][i],
            st.v[1][i],
            st.v[2][i],
            spin(0, i),
            spin(1, i),
            spin(2, i)
        );
    }
    data
}

/// The deck's constants (LAMMPS variables), then `system.in`.
fn constants(s: &Scene, what: &str) -> String {
    let mut p = String::new();
    let (pair, walls) = (&s.pair, &s.plates);
    let _ = writeln!(p, "# Written by `studies lammps`: {what}.");
    for (name, value) in [
        ("dt", s.dt),
        ("gap", s.gap),
        ("skin", s.skin),
        ("g", s.gravity),
        ("omega", s.omega),
        ("phase", s.phase),
        ("kn", pair.secant_stiffness()),
        ("gn", pair.equivalent_damping()),
        ("gt", pair.tangential_damping()),
        ("mu", pair.friction()),
        ("knw", walls.secant_stiffness()),
        ("gnw", walls.equivalent_damping()),
        ("gtw", walls.tangential_damping()),
        ("muw", walls.friction()),
    ] {
        let _ = writeln!(p, "variable {name} equal {value:.17e}");
    }
    let _ = writeln!(
        p,
        "variable dampflag equal {}",
        u8::from(s.tangential == Tangential::CoulombViscous)
    );
    p.push_str("include ${deck}/system.in\n");
    p
}

/// Writes `state.data` (the t = 0 state in the plates' frame, f64, from the scene and
/// seed as our run starts from them) and `protocol.in` (the constants and the schedule)
/// into `dir`, for `studies/lammps/in.from_state`.
pub fn write_deck(t: &Template, dir: &Path) -> Result<()> {
    let s = &t.scene;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let state = simulate::init::initial_state(s)?;
    let a0 = s.amplitude(t.gamma0);
    let (zp, vp, _) = plate(s, a0, 0);
    let frame_state = FrameState {
        z: state.z.iter().map(|z| z - zp).collect(),
        v: [
            state.vx.clone(),
            state.vy.clone(),
            state.vz.iter().map(|v| v - vp).collect(),
        ],
        w: [state.wx.clone(), state.wy.clone(), state.wz.clone()],
        x: state.x,
        y: state.y,
    };
    let what = format!("the t = 0 state of seed {}", s.initial.seed);
    std::fs::write(dir.join("state.data"), data_file(s, &what, &frame_state))?;
    let mut p = constants(s, &format!("{what} and its schedule"));
    let _ = writeln!(
        p,
        "variable steps_per_frame equal {:.17e}",
        frame_period(t)?
    );
    let _ = writeln!(
        p,
        "variable amp equal {a0:.17e}\ninclude ${{deck}}/frames.in"
    );
    let (mut at, mut amplitude) = (0, a0);
    for &(step, gamma) in &t.changes {
        if step > at {
            let _ = writeln!(p, "run {}", step - at);
            at = step;
        }
        // Our plates' velocity jumps at the change; in their frame every particle's
        // velocity jumps by the opposite.
        let after = s.amplitude(gamma);
        let (_, v1, _) = plate(s, amplitude, step);
        let (_, v2, _) = plate(s, after, step);
        let _ = writeln!(
            p,
            "velocity all set NULL NULL {:.17e} sum yes units box\nvariable amp equal {after:.17e}",
            -(v2 - v1)
        );
        amplitude = after;
    }
    ensure!(
        t.end_step > at,
        "the template's run ends at step {} before its last Γ change",
        t.end_step
    );
    let _ = writeln!(p, "run {}", t.end_step - at);
    std::fs::write(dir.join("protocol.in"), p)?;
    Ok(())
}

/// Steps between frames, when the template's frames are evenly spaced in phase (the
/// k-th at round(k P) for a real P); the dump schedule reproduces exactly those steps.
fn frame_period(t: &Template) -> Result<f64> {
    let steps = &t.frame_steps;
    ensure!(steps.len() >= 2, "the template has fewer than 2 frames");
    ensure!(
        steps[0] == 0,
        "the template's first frame is at step {}, not 0 (frames at a drive phase other than the start's are not supported)",
        steps[0]
    );
    let last = *steps.last().expect("two frames at least");
    let p = last as f64 / (steps.len() - 1) as f64;
    for (k, &n) in steps.iter().enumerate() {
        ensure!(
            (k as f64 * p).round() as u64 == n,
            "frame {k} of the template is at step {n}, not at round({k} × {p}): its frames are not evenly spaced"
        );
    }
    Ok(p)
}

/// One snapshot of a LAMMPS text dump (`id x y z vx vy vz omegax omegay omegaz`, sorted
/// by id).
struct Snapshot {
    step: u64,
    /// Per atom (id order): x y z vx vy vz wx wy wz.
    values: Vec<[f64; 9]>,
}

/// Streams the snapshots of a dump file.
struct DumpReader<R> {
    lines: std::io::Lines<R>,
    path: std::path::PathBuf,
}

impl<R: BufRead> DumpReader<R> {
    fn line(&mut self) -> Result<Option<String>> {
        self.lines
            .next()
            .transpose()
            .with_context(|| format!("reading {}", self.path.display()))
    }
    fn expect(&mut self, what: &str) -> Result<String> {
        self.line()?.with_context(|| {
            format!(
                "{}: the dump ends inside a snapshot (expected {what})",
                self.path.display()
            )
        })
    }
    fn next_snapshot(&mut self) -> Result<Option<Snapshot>> {
        let Some(head) = self.line()? else {
            return Ok(None);
        };
        let path = self.path.clone();
        let bad = |what: String| anyhow::anyhow!("{}: {what}", path.display());
        if head.trim() != "ITEM: TIMESTEP" {
            return Err(bad(format!("expected `ITEM: TIMESTEP`, found `{head}`")));
        }
        let step: u64 = self.expect("the step")?.trim().parse()?;
        self.expect("ITEM: NUMBER OF ATOMS")?;
        let n: usize = self.expect("the atom count")?.trim().parse()?;
        for _ in 0..4 {
            self.expect("the box")?;
        }
        let columns = self.expect("the atom columns")?;
        let want = "ITEM: ATOMS id x y z vx vy vz omegax omegay omegaz";
        if columns.trim() != want {
            return Err(bad(format!("expected `{want}`, found `{columns}`")));
        }
        let mut values = vec![[f64::NAN; 9]; n];
        for k in 0..n {
            let line = self.expect("an atom")?;
            let mut fields = line.split_ascii_whitespace();
            let id: usize = fields.next().context("an empty atom line")?.parse()?;
            if id != k + 1 {
                return Err(bad(format!(
                    "step {step}: atom line {k} holds id {id}; the deck sorts by id (dump_modify sort id)"
                )));
            }
            for v in values[k].iter_mut() {
                *v = fields
                    .next()
                    .with_context(|| format!("step {step}, id {id}: a short atom line"))?
                    .parse()?;
            }
        }
        Ok(Some(Snapshot { step, values }))
    }
}

/// What [`import`] did.
#[derive(Debug)]
pub struct Imported {
    pub frames: usize,
}

/// Writes `out`: the template archive with every particle frame replaced by the LAMMPS
/// snapshot of the same step, turned back into our lab frame (z = z' + z_p, v_z = v'_z +
/// ż_p with the frame's own Γ). The geometry, plate samples and protocol events are the
/// template's (the deck ran that schedule); the diagnostics, checkpoints and contact
/// history are ours and are left out. The `run` metadata names LAMMPS as the tool.
pub fn import(
    template_path: &Path,
    dump: &Path,
    out: &Path,
    lammps_version: &str,
) -> Result<Imported> {
    let t = template(template_path)?;
    let s = &t.scene;
    let reader = ArchiveReader::open(template_path)?;
    let mut meta: RunMetadata = reader.run_metadata()?;
    meta.tool = "LAMMPS (dump imported by `studies lammps import`)".into();
    meta.tool_version = lammps_version.into();
    meta.frame_precision = "f32".into();
    let scene_text = reader.scene()?.unwrap_or_default();
    let file =
        std::fs::File::open(dump).with_context(|| format!("cannot open {}", dump.display()))?;
    let mut snapshots = DumpReader {
        lines: BufReader::new(file).lines(),
        path: dump.to_owned(),
    };
    let mut writer = ArchiveWriter::create(out, &WriterOptions::new(), &meta, &scene_text)?;
    let mut frames = 0;
    let mut snapshot: Option<Snapshot> = None;
    for m in reader.messages()? {
        let frame = match m? {
            Message::Frame32(f) => f.to_f64(),
            Message::Frame64(f) => f,
            Message::Diagnostics(_) | Message::Checkpoint(_) | Message::ContactHistory(_) => {
                continue;
            }
            other => {
                writer.write_message(&other)?;
                continue;
            }
        };
        // The first snapshot of the frame's step (a later one of the same step was
        // written after the Γ change's velocity jump).
        while snapshot.as_ref().is_none_or(|sn| sn.step < frame.step) {
            snapshot = snapshots.next_snapshot()?;
            if snapshot.is_none() {
                bail!(
                    "{}: no snapshot at step {} (the template's frame at t = {} s)",
                    dump.display(),
                    frame.step,
                    frame.time
                );
            }
        }
        let sn = snapshot.as_ref().expect("found above");
        ensure!(
            sn.step == frame.step,
            "{}: no snapshot at step {} (the next is at step {})",
            dump.display(),
            frame.step,
            sn.step
        );
        ensure!(
            sn.values.len() == frame.len(),
            "{}: step {} has {} atoms, the template's frame {}",
            dump.display(),
            sn.step,
            sn.values.len(),
            frame.len()
        );
        let (zp, vp, _) = plate(s, s.amplitude(frame.gamma), frame.step);
        let n = frame.len();
        let mut position = Vec::with_capacity(3 * n);
        let mut velocity = Vec::with_capacity(3 * n);
        let mut spin = Vec::with_capacity(if frame.spin.is_empty() { 0 } else { 3 * n });
        for &id in &frame.ids {
            let v = sn.values[id as usize];
            position.extend([v[0] as f32, v[1] as f32, (v[2] + zp) as f32]);
            velocity.extend([v[3] as f32, v[4] as f32, (v[5] + vp) as f32]);
            if !frame.spin.is_empty() {
                spin.extend([v[6] as f32, v[7] as f32, v[8] as f32]);
            }
        }
        writer.write_frame32(&ParticleFrame32 {
            time: frame.time,
            step: frame.step,
            drive_phase: frame.drive_phase,
            gamma: frame.gamma,
            plate_z: frame.plate_z,
            ids: frame.ids.clone(),
            position,
            velocity,
            spin,
        })?;
        frames += 1;
    }
    let sink = writer.finish()?;
    let mut file = sink.into_inner().map_err(|e| e.into_error())?;
    file.flush()?;
    file.sync_all()?;
    Ok(Imported { frames })
}

/// The last checkpoint of a template archive with its Γ, for the force check.
fn last_checkpoint(archive: &Path) -> Result<(Template, schemas::Checkpoint, f64)> {
    let t = template(archive)?;
    let point = simulate::run::resume_point(archive)?;
    let c = point
        .checkpoint
        .with_context(|| format!("{}: no checkpoint", archive.display()))?;
    // Γ in effect at the checkpoint's step: the forces there were computed with it.
    let gamma = t
        .changes
        .iter()
        .take_while(|(n, _)| *n < c.step)
        .last()
        .map_or(t.gamma0, |&(_, g)| g);
    Ok((t, c, gamma))
}

/// Writes, into `dir`, a deck whose only run is `run 0` on the state of the template's
/// last checkpoint: positions x_n and the half-step velocities v_{n−½} = v_n − F_n dt/2m
/// (spins likewise) that our forces F_n at that step were computed with, so that LAMMPS's
/// forces at setup must be ours (`forces.dump`, compared by [`compare_forces`]). A
/// checkpoint at a late step has hundreds of pair and wall contacts with friction.
pub fn write_force_deck(archive: &Path, dir: &Path) -> Result<()> {
    let (t, c, gamma) = last_checkpoint(archive)?;
    let s = &t.scene;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let n = c.ids.len();
    let (zp, vp, ap) = plate(s, s.amplitude(gamma), c.step);
    let half = 0.5 * s.dt;
    let mut st = FrameState {
        x: vec![0.0; n],
        y: vec![0.0; n],
        z: vec![0.0; n],
        v: std::array::from_fn(|_| vec![0.0; n]),
        w: std::array::from_fn(|_| {
            if c.spin.is_empty() {
                Vec::new()
            } else {
                vec![0.0; n]
            }
        }),
    };
    for (slot, &id) in c.ids.iter().enumerate() {
        let i = id as usize;
        st.x[i] = c.position[3 * slot];
        st.y[i] = c.position[3 * slot + 1];
        st.z[i] = c.position[3 * slot + 2] - zp;
        for d in 0..3 {
            let v = c.velocity[3 * slot + d] - half * c.force[3 * slot + d] / s.mass;
            st.v[d][i] = if d == 2 { v - vp } else { v };
            if !c.spin.is_empty() {
                st.w[d][i] = c.spin[3 * slot + d] - half * c.torque[3 * slot + d] / s.inertia;
            }
        }
    }
    let what = format!(
        "the checkpoint at step {} of seed {}",
        c.step, s.initial.seed
    );
    std::fs::write(dir.join("state.data"), data_file(s, &what, &st))?;
    let mut p = constants(s, &format!("{what}, for the force check"));
    let _ = writeln!(
        p,
        "# g_eff = g + z_p'' at the checkpoint's step.\nvariable amp equal {:.17e}\nvariable geff equal {:.17e}\nrun 0\nwrite_dump all custom ${{dir}}/forces.dump id fx fy fz tqx tqy tqz modify sort id format float %.17g",
        s.amplitude(gamma),
        s.gravity + ap
    );
    std::fs::write(dir.join("protocol.in"), p)?;
    Ok(())
}

/// How LAMMPS's forces on a checkpoint's state compare with ours.
#[derive(Debug)]
pub struct ForceComparison {
    pub step: u64,
    /// max |ΔF| / max |F| over the particles.
    pub force: f64,
    /// max |Δτ| / max |τ|.
    pub torque: f64,
    pub particles: usize,
    /// Particles with a pair or wall contact in our state (|F − m g_eff| above 1 % of mg).
    pub in_contact: usize,
}

/// Compares LAMMPS's `forces.dump` (columns `id fx fy fz tqx tqy tqz`, the plates' frame)
/// of [`write_force_deck`]'s deck with the forces our checkpoint holds.
pub fn compare_forces(archive: &Path, dump: &Path) -> Result<ForceComparison> {
    let (t, c, gamma) = last_checkpoint(archive)?;
    let s = &t.scene;
    let (_, _, ap) = plate(s, s.amplitude(gamma), c.step);
    let n = c.ids.len();
    let mut ours = vec![[0.0; 6]; n];
    for (slot, &id) in c.ids.iter().enumerate() {
        for d in 0..3 {
            ours[id as usize][d] = c.force[3 * slot + d];
            ours[id as usize][3 + d] = c.torque.get(3 * slot + d).copied().unwrap_or(0.0);
        }
        // LAMMPS's body force −m (g + z̈_p) against our −m g with moving plates.
        ours[id as usize][2] -= s.mass * ap;
    }
    let text =
        std::fs::read_to_string(dump).with_context(|| format!("cannot read {}", dump.display()))?;
    let mut lines = text.lines().skip_while(|l| !l.starts_with("ITEM: ATOMS"));
    let header = lines.next().context("no ITEM: ATOMS line")?;
    ensure!(
        header.trim() == "ITEM: ATOMS id fx fy fz tqx tqy tqz",
        "{}: columns `{header}`, expected `ITEM: ATOMS id fx fy fz tqx tqy tqz`",
        dump.display()
    );
    let body = s.mass * (s.gravity + ap);
    let (mut df, mut fmax, mut dt, mut tmax) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut count, mut in_contact) = (0, 0);
    for line in lines {
        let v: Vec<f64> = line
            .split_ascii_whitespace()
            .map(str::parse)
            .collect::<Result<_, _>>()?;
        ensure!(v.len() == 7, "a short line `{line}`");
        let i = (v[0] as usize)
            .checked_sub(1)
            .filter(|&i| i < n)
            .with_context(|| format!("atom id {} outside 1..={n}", v[0]))?;
        let o = &ours[i];
        let contact = o[0].abs() + o[1].abs() + (o[2] + body).abs();
        in_contact += usize::from(contact > 0.01 * s.mass * s.gravity);
        for d in 0..3 {
            df = df.max((v[1 + d] - o[d]).abs());
            fmax = fmax.max(o[d].abs());
            dt = dt.max((v[4 + d] - o[3 + d]).abs());
            tmax = tmax.max(o[3 + d].abs());
        }
        count += 1;
    }
    ensure!(
        count == n,
        "{count} atoms in {}, {n} in the checkpoint",
        dump.display()
    );
    Ok(ForceComparison {
        step: c.step,
        force: df / fmax,
        torque: if tmax > 0.0 { dt / tmax } else { dt },
        particles: count,
        in_contact,
    })
}

/// The version line LAMMPS printed at the top of its log (`LAMMPS (29 Sep 2021 - …)`).
pub fn lammps_version(log: &Path) -> Result<String> {
    let text =
        std::fs::read_to_string(log).with_context(|| format!("cannot read {}", log.display()))?;
    text.lines()
        .find(|l| l.starts_with("LAMMPS ("))
        .map(str::to_owned)
        .with_context(|| format!("{}: no `LAMMPS (…)` version line", log.display()))
}

/// Writes a LAMMPS text dump of `frames` (our lab-frame frames, turned into the plates'
/// frame as the deck's dump would hold them): lets the importer be tested without
/// LAMMPS.
pub fn write_dump_of(
    scene: &Scene,
    frames: &[schemas::ParticleFrame64],
    path: &Path,
) -> Result<()> {
    let mut w = BufWriter::new(std::fs::File::create(path)?);
    for f in frames {
        let (zp, vp, _) = plate(scene, scene.amplitude(f.gamma), f.step);
        writeln!(
            w,
            "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS pp pp ff\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z vx vy vz omegax omegay omegaz",
            f.step,
            f.len()
        )?;
        let mut order: Vec<usize> = (0..f.len()).collect();
        order.sort_by_key(|&k| f.ids[k]);
        for k in order {
            let p = &f.position[3 * k..3 * k + 3];
            let v = &f.velocity[3 * k..3 * k + 3];
            let w3 = if f.spin.is_empty() {
                [0.0; 3]
            } else {
                [f.spin[3 * k], f.spin[3 * k + 1], f.spin[3 * k + 2]]
            };
            writeln!(
                w,
                "{} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
                f.ids[k] + 1,
                p[0],
                p[1],
                p[2] - zp,
                v[0],
                v[1],
                v[2] - vp,
                w3[0],
                w3[1],
                w3[2]
            )?;
        }
    }
    w.flush()?;
    Ok(())
}
