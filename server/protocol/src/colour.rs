//! Viridis (van der Walt and Smith, matplotlib), the perceptually uniform map for muscle
//! activation f/Fmax in 0..1: nine stops of the published table, linear in between, in
//! sRGB. The recordings colour their muscles with it and the viewer draws with it.

/// Viridis sampled at 0, 1/8, ..., 1, in sRGB 0..255 (matplotlib's `_viridis_data` at
/// indices 0, 32, ..., 255, rounded).
pub const VIRIDIS_STOPS: [[f64; 3]; 9] = [
    [68.0, 1.0, 84.0],
    [71.0, 44.0, 122.0],
    [59.0, 81.0, 139.0],
    [44.0, 113.0, 142.0],
    [33.0, 144.0, 141.0],
    [39.0, 173.0, 129.0],
    [92.0, 200.0, 99.0],
    [170.0, 220.0, 50.0],
    [253.0, 231.0, 37.0],
];

/// The sRGB colour (0..1) of `x` in 0..1 (clamped).
pub fn viridis_srgb(x: f64) -> [f32; 3] {
    let s = x.clamp(0.0, 1.0) as f32 * 8.0;
    let i = (s.floor() as usize).min(7);
    let f = s - i as f32;
    std::array::from_fn(|k| {
        (VIRIDIS_STOPS[i][k] as f32 * (1.0 - f) + VIRIDIS_STOPS[i + 1][k] as f32 * f) / 255.0
    })
}

/// The sRGB colour of `x` in 0..1 (clamped) as bytes, interpolated in f64.
pub fn viridis_rgb8(x: f64) -> [u8; 3] {
    let s = x.clamp(0.0, 1.0) * 8.0;
    let i = (s.floor() as usize).min(7);
    let f = s - i as f64;
    std::array::from_fn(|k| (VIRIDIS_STOPS[i][k] * (1.0 - f) + VIRIDIS_STOPS[i + 1][k] * f).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_forms_meet_at_the_stops_and_agree_in_between() {
        for (k, stop) in VIRIDIS_STOPS.iter().enumerate() {
            let x = k as f64 / 8.0;
            assert_eq!(viridis_rgb8(x).map(f64::from), *stop);
            assert_eq!(viridis_srgb(x).map(|v| (v * 255.0).round() as f64), *stop);
        }
        for k in 0..=100 {
            let x = k as f64 / 100.0;
            let (a, b) = (viridis_srgb(x), viridis_rgb8(x));
            for c in 0..3 {
                assert!((a[c] * 255.0 - b[c] as f32).abs() <= 0.5 + 1e-3, "{x}");
            }
        }
        assert_eq!(viridis_rgb8(-1.0), viridis_rgb8(0.0));
        assert_eq!(viridis_rgb8(2.0), viridis_rgb8(1.0));
    }
}
