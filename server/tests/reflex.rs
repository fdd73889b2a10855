//! The stretch reflex (Fig. 5, Table 3): a stretched or lengthening muscle pulls harder,
//! a shortened one less, by exactly Kp and Kd; the total stays within [0, Fmax].

#![allow(clippy::needless_range_loop)] // index loops mirror the matrix notation of the checks

use handwheel::control::reflex::{apply_reflex, ReflexGains};
use handwheel::model::muscle_geometry::MAX_MUSCLES;

#[test]
fn reflex_is_a_pd_law_on_length_clamped_to_the_muscle() {
    let gains = ReflexGains {
        kp_n_per_m: 6000.0,
        kd_n_s_per_m: 1000.0,
    };
    let fmax = [100.0; MAX_MUSCLES];
    let reference = [50.0; MAX_MUSCLES];
    let desired = [0.2; MAX_MUSCLES];
    let mut length = desired;
    let mut velocity = [0.0; MAX_MUSCLES];
    length[0] += 1e-3; // stretched by 1 mm: +6 N
    length[1] -= 2e-3; // shortened by 2 mm: -12 N
    velocity[2] = 0.01; // lengthening at 10 mm/s: +10 N
    length[3] += 0.1; // far too long: clamped to Fmax
    length[4] -= 0.1; // far too short: clamped to zero
    let mut out = [0.0; MAX_MUSCLES];
    apply_reflex(
        &gains,
        &fmax,
        &reference,
        &length,
        &desired,
        &velocity,
        &[0.0; MAX_MUSCLES],
        &mut out,
    );
    assert!((out[0] - 56.0).abs() < 1e-9);
    assert!((out[1] - 38.0).abs() < 1e-9);
    assert!((out[2] - 60.0).abs() < 1e-9);
    assert_eq!(out[3], 100.0);
    assert_eq!(out[4], 0.0);
    assert!((out[5] - 50.0).abs() < 1e-12, "no error, no reflex");
}
