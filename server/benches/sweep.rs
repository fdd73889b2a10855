//! A sweep on every core: 32 runs of the default 10 s lane change (the high-fidelity car),
//! 32 with the internal plant, and 32 with the anatomical arm on the car, through
//! `sim::sweep::run_points` (rayon's global pool).
//! BENCHMARKS.md scales the medians to 1000 runs.

use criterion::{criterion_group, criterion_main, Criterion};
use handwheel::model::Model;
use handwheel::sim::sweep::{run_points, Shard, SweepAxis, SweepSpec};
use handwheel::sim::ParamsPatch;

fn benches(c: &mut Criterion) {
    let m = Model::paper().unwrap();
    let mut group = c.benchmark_group("sweep_32_lane_changes");
    group.sample_size(10);
    for (name, arm, plant) in [
        ("vehicle", "paper", "vehicle"),
        ("internal", "paper", "internal"),
        ("anatomical_vehicle", "anatomical", "vehicle"),
    ] {
        let spec = SweepSpec {
            base: ParamsPatch {
                arm: Some(arm.parse().unwrap()),
                plant: Some(plant.parse().unwrap()),
                ..Default::default()
            },
            axes: vec![SweepAxis::parse("grip_deg=60:90:32").unwrap()],
            list: Vec::new(),
        };
        let points = spec.points(&m, Shard::WHOLE).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| run_points(&m, &points, false, &|| {}).unwrap())
        });
    }
    group.finish();
}

criterion_group!(sweep, benches);
criterion_main!(sweep);
