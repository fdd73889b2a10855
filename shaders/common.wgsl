// Shared by every shader (prepended by `src/shaders.rs`): the view's camera and the
// output encoding.

struct Camera {
    view_proj: mat4x4<f32>,
    // World position of the eye (w unused).
    eye: vec4<f32>,
    // Unit vector toward the light (w unused).
    light_dir: vec4<f32>,
    // x: 1 when the target is not an sRGB format and the shader must encode; y, z, w unused.
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> camera: Camera;

fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(max(c, vec3<f32>(0.0)), vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

// Linear light to what the render target stores.
fn to_target(c: vec3<f32>) -> vec3<f32> {
    let clamped = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    if camera.params.x > 0.5 {
        return linear_to_srgb(clamped);
    }
    return clamped;
}
