//! Small 3D helpers shared by the model.

/// A 3-vector (m, N, or whatever the name says), f64.
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 3 x 3 matrix, f64.
pub type Mat3 = nalgebra::Matrix3<f64>;

/// Rotation about the z axis by `a` (right-handed).
pub fn rot_z(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rotation about the y axis by `a` (right-handed).
pub fn rot_y(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// All entries finite.
pub fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// Rotation about the unit axis `axis` by `a` (right-handed; Rodrigues' formula).
pub fn rot_axis(axis: &Vec3, a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    let k = Mat3::new(0.0, -axis.z, axis.y, axis.z, 0.0, -axis.x, -axis.y, axis.x, 0.0);
    Mat3::identity() + k * s + k * k * (1.0 - c)
}

/// The inertia tensor of `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` (OpenSim's order), kg m^2.
pub fn inertia_tensor(i: &[f64; 6]) -> Mat3 {
    Mat3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2])
}
