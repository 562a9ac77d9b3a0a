//! One head-on pair collision and one plate collision with a scene's laws and dt, as
//! `simulate::collision` measures them (first touch half a step after a step, relative
//! normal speed 0.1 m/s): prints, per partner, the measured restitution and contact
//! time, the initial set-up and the law's parts and coefficients (k_h and the Tsuji or
//! viscoelastic coefficient for a Hertz law), so that another code can repeat the same collision
//! (`bench/contact_vs_lammps.sh` does, with LAMMPS). `collision SCENE`.

use simulate::collision::{IMPACT_SPEED, Partner, collide_at};
use simulate::scene::Scene;

fn main() {
    let path = std::env::args().nth(1).expect("usage: collision SCENE");
    let (scene, _) = Scene::from_file(path.as_ref()).unwrap_or_else(|e| panic!("{e}"));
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
        let c = collide_at(&scene, partner, offset, IMPACT_SPEED).unwrap_or_else(|e| panic!("{e}"));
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
