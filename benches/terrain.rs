//! What a terrain costs (docs/model.md §10): the search's hot path (one
//! hip's margin on a prepared stage) and a full report, level against a
//! slope and stairs, at the paper case's hip.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use gaitplan::model::terrain::Terrain;
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::{Gait, HipKnots, Model, Preset, Robot, Sampling, Stage};

fn bench(c: &mut Criterion) {
    let hip = HipKnots {
        x_sd: 0.15,
        x_ed: 0.28,
    };
    let gait = Gait {
        hip_height: 0.6,
        ..Preset::PaperFig7.gait()
    };
    for (name, terrain) in [
        ("level", Terrain::Level),
        ("slope", Terrain::Slope { angle: 0.1 }),
        (
            "stairs",
            Terrain::Stairs {
                rise: 0.1,
                riser_offset: 0.265,
            },
        ),
    ] {
        let m = Model::on(Robot::default(), gait, Sampling::default(), terrain).unwrap();
        let stage = Stage::new(&m);
        c.bench_function(&format!("terrain/margin/{name}"), |b| {
            b.iter(|| {
                let h = HipTrajectory::two_knot(&m.gait, black_box(hip));
                stage.margin(&h).unwrap()
            })
        });
        c.bench_function(&format!("terrain/stage/{name}"), |b| {
            b.iter(|| Stage::new(black_box(&m)))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
