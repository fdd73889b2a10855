//! The whole closed loop: 10 s of the default lane change (internal plant), both criteria.

use criterion::{criterion_group, criterion_main, Criterion};
use handwheel::model::Model;
use handwheel::sim::{run, ParamsPatch, RunParams};

fn benches(c: &mut Criterion) {
    let m = Model::paper().unwrap();
    let mut group = c.benchmark_group("closed_loop_10s_lane_change");
    group.sample_size(10);
    for criterion in ["reaction", "torque"] {
        let p = RunParams::from_patch(
            &m,
            &ParamsPatch {
                criterion: Some(criterion.into()),
                ..Default::default()
            },
        )
        .unwrap();
        group.bench_function(criterion, |b| b.iter(|| run(&m, &p).unwrap()));
    }
    group.finish();
}

criterion_group!(closed_loop, benches);
criterion_main!(closed_loop);
