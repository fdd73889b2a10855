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
    let mut fs = ForceSharing::new(ForceSharingConfig {
        fmax_n: m.muscles.fmax(),
        reserve_optimal_torque_nm: m.control.force_sharing.reserve_optimal_torque_nm,
    });
    let feasible = [0.5, 2.5, 1.2];
    let infeasible = [0.5, 20.0, -5.0];
    c.bench_function("force_sharing_feasible", |b| {
        b.iter(|| fs.solve(&geometry, std::hint::black_box(&feasible)).unwrap())
    });
    c.bench_function("force_sharing_with_reserves", |b| {
        b.iter(|| fs.solve(&geometry, std::hint::black_box(&infeasible)).unwrap())
    });
    let ts = &m.control.torque_sharing;
    let sw = &m.control.steering_internal_model;
    let mut sharing = TorqueSharing::new(TorqueSharingConfig {
        criterion: handwheel::control::Criterion::Reaction,
        w1: ts.w1,
        w2: ts.w2,
        tracking_unit_rad: ts.tracking_unit_rad,
        reaction_unit_n: ts.reaction_unit_n,
        torque_unit_nm: ts.torque_unit_nm,
        horizon_s: ts.prediction_horizon_s,
        torque_limits_nm: [
            ts.torque_limit_shoulder_z_nm,
            ts.torque_limit_shoulder_y_nm,
            ts.torque_limit_elbow_nm,
        ],
        k_sw_nm_per_rad: sw.k_sw_nm_per_rad,
        c_sw_nm_s_per_rad: sw.c_sw_nm_s_per_rad,
    });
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
