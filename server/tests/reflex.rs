//! The stretch reflex (Fig. 5, Table 3): a stretched or lengthening muscle pulls harder,
//! a shortened one less, by exactly Kp and Kd; gains scaled by F0 keep their mean; a
//! delayed reflex acts on the errors measured a delay earlier.

use handwheel::control::reflex::{per_muscle_gains, reflex_force, ReflexGains, ReflexHistory, ReflexScaling};
use handwheel::model::muscle_geometry::MAX_MUSCLES;

const GAINS: ReflexGains = ReflexGains {
    kp_n_per_m: 6000.0,
    kd_n_s_per_m: 1000.0,
};

#[test]
fn reflex_is_a_pd_law_on_length_and_lengthening_speed() {
    assert!((reflex_force(GAINS.kp_n_per_m, GAINS.kd_n_s_per_m, 1e-3, 0.0) - 6.0).abs() < 1e-12); // stretched 1 mm
    assert!((reflex_force(GAINS.kp_n_per_m, GAINS.kd_n_s_per_m, -2e-3, 0.0) + 12.0).abs() < 1e-12); // shortened 2 mm
    assert!((reflex_force(GAINS.kp_n_per_m, GAINS.kd_n_s_per_m, 0.0, 0.01) - 10.0).abs() < 1e-12); // 10 mm/s
    assert_eq!(reflex_force(GAINS.kp_n_per_m, GAINS.kd_n_s_per_m, 0.0, 0.0), 0.0);
}

#[test]
fn gains_scaled_by_f0_are_in_proportion_and_keep_their_mean() {
    let mut fmax = [0.0; MAX_MUSCLES];
    fmax[..4].copy_from_slice(&[100.0, 300.0, 50.0, 750.0]);
    let (kp, kd) = per_muscle_gains(&GAINS, ReflexScaling::F0, &fmax, 4);
    let mean_kp = kp[..4].iter().sum::<f64>() / 4.0;
    assert!((mean_kp - GAINS.kp_n_per_m).abs() < 1e-9);
    assert!((kp[3] / kp[0] - 7.5).abs() < 1e-12 && (kd[1] / kd[2] - 6.0).abs() < 1e-12);
    let (kp, _) = per_muscle_gains(&GAINS, ReflexScaling::Absolute, &fmax, 4);
    assert!(kp[..4].iter().all(|k| *k == GAINS.kp_n_per_m));
}

#[test]
fn a_delayed_reflex_sees_the_errors_a_delay_old() {
    // Errors measured every 10 ms: muscle 0's length error is t (s) itself, its speed
    // error 1 m/s; a 25 ms delay at 4 ms into the interval after the sample at t = 0.1 s
    // sees the error of t = 0.079 s, between two samples.
    let mut h = ReflexHistory::new(0.01, 0.025);
    for k in 0..=10 {
        let mut e = [0.0; MAX_MUSCLES];
        e[0] = k as f64 * 0.01;
        h.push(&e, &[1.0; MAX_MUSCLES]);
    }
    let (e, edot) = h.delayed(0, 0.004);
    assert!((e - 0.079).abs() < 1e-12, "{e}");
    assert!((edot - 1.0).abs() < 1e-12);
    // Before the run has as long a past, the oldest error kept.
    let mut young = ReflexHistory::new(0.01, 0.1);
    young.push(&[0.5; MAX_MUSCLES], &[0.0; MAX_MUSCLES]);
    young.push(&[0.7; MAX_MUSCLES], &[0.0; MAX_MUSCLES]);
    assert!((young.delayed(3, 0.0).0 - 0.5).abs() < 1e-15);
}
