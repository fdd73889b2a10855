//! Colours: viridis for activation f/Fmax in 0..1 (the protocol's map, which the
//! recordings use too), sRGB to linear light for the shaders.

pub use handwheel_protocol::colour::viridis_srgb;

/// sRGB (0..1) to linear light, for the shaders, which light in linear space.
pub fn srgb_to_linear(c: [f32; 3]) -> [f32; 3] {
    c.map(|v| {
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    })
}

/// A colour given as sRGB bytes, in linear light with alpha 1.
pub fn rgb(r: u8, g: u8, b: u8) -> [f32; 4] {
    let [r, g, b] = srgb_to_linear([r as f32 / 255.0, g as f32 / 255.0, b as f32 / 255.0]);
    [r, g, b, 1.0]
}

/// `colour` with alpha `a`: below 1 it is drawn translucent (see `scene::instances`).
pub fn with_alpha(colour: [f32; 4], a: f32) -> [f32; 4] {
    [colour[0], colour[1], colour[2], a]
}

/// The activation colour in linear light with alpha 1.
pub fn activation_colour(x: f64) -> [f32; 4] {
    let [r, g, b] = srgb_to_linear(viridis_srgb(x));
    [r, g, b, 1.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_lightness_rises() {
        assert_eq!(viridis_srgb(0.0), [68.0 / 255.0, 1.0 / 255.0, 84.0 / 255.0]);
        assert_eq!(viridis_srgb(1.0), [253.0 / 255.0, 231.0 / 255.0, 37.0 / 255.0]);
        assert_eq!(viridis_srgb(-3.0), viridis_srgb(0.0));
        // Perceptual: the luminance rises monotonically along the map.
        let luminance = |c: [f32; 3]| {
            let [r, g, b] = srgb_to_linear(c);
            0.2126 * r + 0.7152 * g + 0.0722 * b
        };
        let mut last = -1.0;
        for k in 0..=100 {
            let y = luminance(viridis_srgb(k as f64 / 100.0));
            assert!(y > last, "luminance falls at {k}");
            last = y;
        }
    }

    #[test]
    fn srgb_round_trip() {
        for v in [0.0f32, 0.01, 0.2, 0.5, 1.0] {
            let l = srgb_to_linear([v; 3])[0];
            let back = if l <= 0.0031308 {
                l * 12.92
            } else {
                1.055 * l.powf(1.0 / 2.4) - 0.055
            };
            assert!((back - v).abs() < 1e-6);
        }
    }
}
