//! Criterion bench of one physics step of one robot (dt 0.5 ms), standing and trotting.
//! `cargo bench --bench sim_step`; `rhyloc bench` gives the same figures as JSON.

use criterion::{Criterion, criterion_group, criterion_main};
use rhyloc::config::{SimConfig, TerrainKind};
use rhyloc::scenario::{Gait, gait_targets};
use rhyloc::sim::{Sim, Terrain};

fn bench(c: &mut Criterion) {
    let model = rhyloc::robot::urdf::load(&rhyloc::default_urdf_path()).expect("bundled URDF");
    let cfg = SimConfig::default();
    for gait in [Gait::Stand, Gait::Trot] {
        let mut sim = Sim::new(
            &model,
            &cfg,
            Terrain::new(TerrainKind::Flat, &cfg.terrain, 0),
        );
        let mut n = 0usize;
        c.bench_function(&format!("physics_step_{gait:?}").to_lowercase(), |b| {
            b.iter(|| {
                if n.is_multiple_of(20) {
                    sim.set_q_target(&gait_targets(&model, gait, sim.time_s(), &sim.state()));
                }
                n += 1;
                sim.step();
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
