//! One head-on pair collision and one plate collision with a scene's laws and dt, as
//! `simulate::collision` measures them (first touch half a step after a step, relative
//! normal speed 0.1 m/s): prints, per partner, the measured restitution and contact
//! time, the initial set-up and the law's parts and coefficients (k_h and the Tsuji or
//! viscoelastic coefficient for a Hertz law), so that another code can repeat the same collision
//! (`bench/contact_vs_lammps.sh` does, with LAMMPS). `collision SCENE`.
//!
//! `collision SCENE D1 D2` collides unequal spheres instead, of diameters D1 and D2 in
//! units of the scene's σ (per-particle diameters, masses at the material density; the
//! plate collision is the D1 sphere's), for `bench/unequal_pair_vs_lammps.sh`.

use simulate::collision::{IMPACT_SPEED, Partner, collide_unequal};
use simulate::scene::Scene;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("usage: collision SCENE [D1 D2]");
    let (scene, _) = Scene::from_file(path.as_ref()).unwrap_or_else(|e| panic!("{e}"));
    let sizes = match (args.get(2), args.get(3)) {
        (Some(a), Some(b)) => {
            let rel = |x: &String| -> f64 {
                x.parse()
                    .unwrap_or_else(|e| panic!("diameter {x:?} (in σ): {e}"))
            };
            Some([rel(a) * scene.diameter, rel(b) * scene.diameter])
        }
        _ => None,
    };
    let offset = 0.5;
    println!(
        "partner\trestitution\tcontact_time_s\tinitial_gap_m\tspeed_m_s\tdt_s\tk_n\tgamma_n\t\
         elastic\tdamping_model\telastic_stiffness\tdamping_coefficient\teffective_mass_kg"
    );
    for partner in [Partner::Pair, Partner::Plate] {
        let law = match partner {
            Partner::Pair => scene.pair,
            Partner::Plate => scene.plates,
        };
        let c = collide_unequal(&scene, partner, offset, IMPACT_SPEED, sizes)
            .unwrap_or_else(|e| panic!("{e}"));
        // The set-up of `collide_at`: the gap closes after two contact times and `offset` steps.
        let gap = IMPACT_SPEED * (2.0 * law.contact_time + offset * scene.dt);
        println!(
            "{}\t{:.9}\t{:.9e}\t{:.12e}\t{}\t{:.12e}\t{:.12e}\t{}\t{}\t{}\t{:.12e}\t{:.12e}\t{:.12e}",
            partner.name(),
            c.restitution,
            c.contact_time,
            gap,
            IMPACT_SPEED,
            scene.dt,
            law.secant_stiffness(),
            law.equivalent_damping(),
            law.elastic.part().name(),
            law.damping.part().name(),
            law.elastic_stiffness(),
            law.damping_coefficient(),
            law.effective_mass
        );
    }
}
