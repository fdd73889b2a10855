//! The whole closed loop: 10 s of the default lane change, both criteria on the internal
//! plant and the default (reaction) on the high-fidelity car; and one 1 ms step of the car.

use criterion::{criterion_group, criterion_main, Criterion};
use handwheel::model::car::vehicle_plant::VehiclePlant;
use handwheel::model::plant::Plant;
use handwheel::model::Model;
use handwheel::sim::{run, ParamsPatch, RunParams};

fn benches(c: &mut Criterion) {
    let m = Model::paper().unwrap();
    let mut group = c.benchmark_group("closed_loop_10s_lane_change");
    group.sample_size(10);
    for (plant, criterion) in [
        ("internal", "reaction"),
        ("internal", "torque"),
        ("vehicle", "reaction"),
    ] {
        let patch = ParamsPatch {
            plant: Some(plant.into()),
            criterion: Some(criterion.into()),
            ..Default::default()
        };
        let p = RunParams::from_patch(&m, &patch).unwrap();
        group.bench_function(format!("{plant}_{criterion}"), |b| {
            b.iter(|| run(&m, &p).unwrap())
        });
    }
    group.finish();
    let mut car = VehiclePlant::new(&m.car, 10.0, m.arm.gravity_m_s2);
    c.bench_function("car_step_1ms", |b| {
        b.iter(|| car.advance(1e-3, std::hint::black_box(0.1), 0.1))
    });
}

criterion_group!(closed_loop, benches);
criterion_main!(closed_loop);
