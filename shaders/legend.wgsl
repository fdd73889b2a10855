// Screen-space quads in the viewport's normalised coordinates: the activation colour
// bar (viridis, f/Fmax 0 at the left to 1 at the right) and its frame. Renderer:
// src/renderer/legend.rs.

struct VertexIn {
    @location(0) position: vec2<f32>,
    @location(1) colour: vec3<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) colour: vec3<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = vec4<f32>(v.position, 0.0, 1.0);
    out.colour = v.colour;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(to_target(in.colour), 1.0);
}
