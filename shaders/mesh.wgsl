// Instanced, lit unit shapes (cylinder, sphere, cube): every solid of the arm, the wheel,
// the road and the car. Renderer: src/renderer/mesh.rs.

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

struct InstanceIn {
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) n0: vec4<f32>,
    @location(7) n1: vec4<f32>,
    @location(8) n2: vec4<f32>,
    @location(9) colour: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_normal: vec3<f32>,
    @location(1) world_position: vec3<f32>,
    @location(2) colour: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn, i: InstanceIn) -> VertexOut {
    let model = mat4x4<f32>(i.m0, i.m1, i.m2, i.m3);
    let normal_matrix = mat3x3<f32>(i.n0.xyz, i.n1.xyz, i.n2.xyz);
    let world = model * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = camera.view_proj * world;
    out.world_normal = normal_matrix * v.normal;
    out.world_position = world.xyz;
    out.colour = i.colour;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let view_dir = normalize(camera.eye.xyz - in.world_position);
    var n = normalize(in.world_normal);
    // Two-sided: a face seen from behind is lit as its front.
    if dot(n, view_dir) < 0.0 {
        n = -n;
    }
    let l = camera.light_dir.xyz;
    let diffuse = max(dot(n, l), 0.0);
    let h = normalize(l + view_dir);
    let specular = 0.18 * pow(max(dot(n, h), 0.0), 40.0);
    // Hemisphere ambient: sky above, ground below.
    let sky = 0.5 + 0.5 * n.z;
    let ambient = mix(vec3<f32>(0.16, 0.15, 0.14), vec3<f32>(0.34, 0.36, 0.40), sky);
    let lit = in.colour.rgb * (ambient + 0.78 * diffuse) + vec3<f32>(specular);
    // Alpha below 1: a translucent solid (the bones), blended by the translucent pipeline.
    return vec4<f32>(to_target(lit), in.colour.a);
}
