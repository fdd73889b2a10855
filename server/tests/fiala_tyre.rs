//! The Fiala tyre against values worked out by hand at chosen slips, loads and
//! frictions, through the transition to full sliding.

use handwheel::model::fiala_tyre::{FialaParams, LaggedSlip};

/// Numbers chosen so that the hand calculations come out round:
/// C_alpha = 60 kN/rad, C_kappa = 80 kN, Fz = 4 kN, w = 0.2 m.
fn tyre(mu_max: f64, mu_min: f64) -> FialaParams {
    FialaParams {
        cornering_stiffness_n_per_rad: 60_000.0,
        longitudinal_stiffness_n: 80_000.0,
        mu_max,
        mu_min,
        contact_width_m: 0.2,
        relaxation_length_x_m: 0.1,
        relaxation_length_y_m: 0.4,
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9 * b.abs().max(1.0)
}

#[test]
fn lateral_force_and_aligning_moment_by_hand() {
    let t = tyre(1.0, 1.0);
    // tan(alpha) = 0.1: H = 1 - 60000 * 0.1 / (3 * 4000) = 0.5,
    // Fy = -4000 (1 - 0.125) = -3500 N, Mz = 4000 * 0.2 * 0.5 * 0.125 = 50 N m.
    let f = t.forces(4000.0, 0.0, 0.1f64.atan());
    assert!(close(f.fy_n, -3500.0), "{}", f.fy_n);
    assert!(close(f.mz_nm, 50.0), "{}", f.mz_nm);
    // tan(alpha) = 0.05: H = 0.75, Fy = -4000 (1 - 0.421875) = -2312.5, Mz = 800 * 0.25 * 0.421875 = 84.375.
    let f = t.forces(4000.0, 0.0, 0.05f64.atan());
    assert!(close(f.fy_n, -2312.5) && close(f.mz_nm, 84.375));
    // Odd in alpha.
    let g = t.forces(4000.0, 0.0, -(0.05f64.atan()));
    assert!(close(g.fy_n, 2312.5) && close(g.mz_nm, -84.375));
    // Small slip: the cornering stiffness. tan = 1e-4: H = 1 - 5e-4, Fy = -4000 (1 - H^3) ~ -C tan.
    let f = t.forces(4000.0, 0.0, 1e-4f64.atan());
    assert!((f.fy_n + 60_000.0 * 1e-4).abs() < 0.01 * 6.0);
}

#[test]
fn full_sliding_beyond_the_critical_slip_angle() {
    let t = tyre(1.0, 1.0);
    // alpha_c = atan(3 * 4000 / 60000) = atan(0.2): H = 0 there, Fy = -mu Fz, Mz = 0.
    let at = t.forces(4000.0, 0.0, 0.2f64.atan() - 1e-12);
    assert!((at.fy_n + 4000.0).abs() < 1e-6 && at.mz_nm.abs() < 1e-6);
    for tan in [0.25, 0.5, 1.0] {
        let f = t.forces(4000.0, 0.0, f64::atan(tan));
        assert!(close(f.fy_n, -4000.0) && f.mz_nm == 0.0);
    }
    // The aligning moment peaks before the force saturates and falls to zero at alpha_c.
    let mz = |tan: f64| t.forces(4000.0, 0.0, tan.atan()).mz_nm;
    assert!(mz(0.05) > mz(0.1) && mz(0.1) > mz(0.19) && mz(0.19) > 0.0);
}

#[test]
fn longitudinal_force_by_hand() {
    let t = tyre(1.0, 1.0);
    // kappa_c = 4000 / (2 * 80000) = 0.025.
    assert!(close(t.forces(4000.0, 0.01, 0.0).fx_n, 800.0));
    // Beyond: 4000 - 4000^2 / (4 * 0.05 * 80000) = 3000 N.
    assert!(close(t.forces(4000.0, 0.05, 0.0).fx_n, 3000.0));
    assert!(close(t.forces(4000.0, -0.05, 0.0).fx_n, -3000.0));
    // Continuous at kappa_c: both branches give 2000 N.
    let below = t.forces(4000.0, 0.025 - 1e-12, 0.0).fx_n;
    let above = t.forces(4000.0, 0.025 + 1e-12, 0.0).fx_n;
    assert!((below - 2000.0).abs() < 1e-6 && (above - 2000.0).abs() < 1e-6);
}

#[test]
fn friction_falls_with_combined_slip_and_scales_with_load() {
    // mu_max 1.0, mu_min 0.8: kappa = 0.03, tan(alpha) = 0.04 -> s = 0.05, mu = 0.99.
    let t = tyre(1.0, 0.8);
    let f = t.forces(4000.0, 0.03, 0.04f64.atan());
    let grip = 0.99 * 4000.0;
    // kappa_c = 3960 / 160000 = 0.02475 < 0.03: sliding branch.
    assert!(close(f.fx_n, grip - grip * grip / (4.0 * 0.03 * 80_000.0)));
    let h = 1.0 - 60_000.0 * 0.04 / (3.0 * grip);
    assert!(close(f.fy_n, -grip * (1.0 - h * h * h)));
    // Full sliding at s >= 1 uses mu_min: tan(alpha) = 1 -> Fy = -0.8 Fz.
    assert!(close(t.forces(5000.0, 0.0, 1f64.atan()).fy_n, -4000.0));
    // Combined slip stays inside the friction circle: both branches near saturation.
    let both = t.forces(4000.0, 0.2, 0.15f64.atan());
    let mu = 1.0 - 0.2 * (0.2f64.hypot(0.15)).min(1.0);
    assert!(
        (both.fx_n.hypot(both.fy_n) - mu * 4000.0).abs() < 1e-6,
        "on the circle"
    );
    // No load, no force.
    let none = t.forces(0.0, 0.1, 0.1);
    assert!(none.fx_n == 0.0 && none.fy_n == 0.0 && none.mz_nm == 0.0);
}

#[test]
fn relaxation_is_a_first_order_lag_with_time_constant_sigma_over_speed() {
    let t = tyre(1.0, 1.0);
    let mut slip = LaggedSlip::default();
    // 20 m/s with 0.4 m/s of lateral slip velocity: steady tan(alpha) = 0.02, tau = 0.4 / 20 = 20 ms.
    let (u, vy) = (20.0, 0.4);
    let dt = 1e-3;
    for _ in 0..20 {
        t.relax(&mut slip, u, 0.0, vy, dt);
    }
    let expected = 0.02 * (1.0 - (-1.0f64).exp());
    assert!(
        (slip.tan_alpha - expected).abs() < 1e-12,
        "{} vs {expected}",
        slip.tan_alpha
    );
    for _ in 0..1000 {
        t.relax(&mut slip, u, 0.0, vy, dt);
    }
    assert!((slip.tan_alpha - 0.02).abs() < 1e-12);
    // Longitudinal: braking slip velocity v_sx = +0.2 m/s gives kappa -> -0.01.
    for _ in 0..1000 {
        t.relax(&mut slip, u, 0.2, vy, dt);
    }
    assert!((slip.kappa + 0.01).abs() < 1e-12);
}
