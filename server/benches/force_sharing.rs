//! One force-sharing solve (Eq. 6-8, clarabel) and one torque-sharing solve (Eq. 3-5) at
//! the default lane change's starting pose.

use criterion::{criterion_group, criterion_main, Criterion};
use handwheel::control::{ForceSharing, ForceSharingConfig, TorqueSharing, TorqueSharingConfig};
use handwheel::model::closed_chain::ChainState;
use handwheel::model::muscle_geometry::MuscleGeometry;
use handwheel::model::Model;

fn benches(c: &mut Criterion) {
    let m = Model::paper().unwrap();
    let chain = ChainState::new(&m, m.wheel.grip_rad, 0.1, 0.2).unwrap();
    let geometry = MuscleGeometry::new(&m.muscles, &chain.frames, false);
    let mut fs = ForceSharing::new(ForceSharingConfig::from_model(&m));
    let feasible = [0.5, 2.5, 1.2];
    let infeasible = [0.5, 20.0, -5.0];
    c.bench_function("force_sharing_feasible", |b| {
        b.iter(|| fs.solve(&geometry, std::hint::black_box(&feasible)).unwrap())
    });
    c.bench_function("force_sharing_with_reserves", |b| {
        b.iter(|| fs.solve(&geometry, std::hint::black_box(&infeasible)).unwrap())
    });
    let mut sharing = TorqueSharing::new(TorqueSharingConfig::from_model(
        &m,
        handwheel::control::Criterion::Reaction,
        m.control.torque_sharing.w1,
        m.control.torque_sharing.w2,
    ));
    c.bench_function("torque_sharing", |b| {
        b.iter(|| sharing.solve(&chain, std::hint::black_box(0.12), 0.3).unwrap())
    });
    c.bench_function("chain_state", |b| {
        b.iter(|| ChainState::new(&m, m.wheel.grip_rad, std::hint::black_box(0.1), 0.2).unwrap())
    });
    c.bench_function("muscle_geometry", |b| {
        b.iter(|| MuscleGeometry::new(&m.muscles, std::hint::black_box(&chain.frames), false))
    });
}

criterion_group!(force_sharing, benches);
criterion_main!(force_sharing);
