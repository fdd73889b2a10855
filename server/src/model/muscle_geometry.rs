//! The 14 muscles of Table 1: lengths, lengthening velocities and the 3x14 moment-arm
//! matrix, analytic.
//!
//! A muscle is a straight line from origin to insertion (paper Sec. 2.1), or, with the
//! optional elbow wrap on (assets/model/muscles.toml), the shortest path over the
//! posterior side of a cylinder whose axis is the elbow's. Moment arms are the length
//! derivatives, `r_ij = -dl_i/dq_j`, so that the joint torques of muscle forces `f` are
//! `T = R f` (the balance of Eq. 6) and the lengthening velocity is `ldot = -R^T qdot`.

use super::assets::MusclesFile;
use super::kinematics::ArmFrames;
use super::{positive, N_JOINTS};
use crate::math::Vec3;
use crate::HandwheelError;

/// Number of muscles (Table 1).
pub const N_MUSCLES: usize = 14;

/// The body a muscle point is fixed on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Body {
    /// The torso, whose frame is the world frame.
    Torso,
    /// The humerus.
    Humerus,
    /// The forearm (ulna and radius as one rigid body).
    Forearm,
}

impl Body {
    fn parse(name: &str, muscle: &str) -> Result<Self, HandwheelError> {
        match name {
            "torso" => Ok(Body::Torso),
            "humerus" => Ok(Body::Humerus),
            "forearm" => Ok(Body::Forearm),
            other => Err(HandwheelError::Asset {
                file: "muscles.toml".into(),
                message: format!("muscle {muscle}: unknown body `{other}` (torso, humerus, forearm)"),
            }),
        }
    }

    /// The joints whose motion moves this body, chain order.
    pub fn moving_joints(self) -> &'static [usize] {
        match self {
            Body::Torso => &[],
            Body::Humerus => &[0, 1],
            Body::Forearm => &[0, 1, 2],
        }
    }

    /// Position in the torso frame of a point given in this body's frame.
    pub fn to_world(self, frames: &ArmFrames, local: &Vec3) -> Vec3 {
        match self {
            Body::Torso => *local,
            Body::Humerus => frames.humerus * local,
            Body::Forearm => frames.elbow + frames.forearm * local,
        }
    }
}

/// One muscle of Table 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Muscle {
    /// Short name, as in Table 1 (for example `DELT`).
    pub name: String,
    /// Anatomical name.
    pub full_name: String,
    /// Maximum force (N), Table 1.
    pub fmax_n: f64,
    /// The body the origin is fixed on.
    pub origin_body: Body,
    /// Origin in the frame of `origin_body`, from its proximal joint (m), Table 1.
    pub origin_m: Vec3,
    /// The body the insertion is fixed on.
    pub insertion_body: Body,
    /// Insertion in the frame of `insertion_body`, from its proximal joint (m), Table 1.
    pub insertion_m: Vec3,
    /// Whether the path wraps over the elbow cylinder when the wrap is on.
    pub wraps_elbow: bool,
}

/// The 14 muscles and the optional elbow wrap.
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleSet {
    /// The muscles, in Table 1 order.
    pub muscles: Vec<Muscle>,
    /// Whether the elbow wrap is on unless a run says otherwise.
    pub elbow_wrap_default: bool,
    /// Radius of the elbow's wrapping cylinder (m).
    pub elbow_wrap_radius_m: f64,
}

impl MuscleSet {
    /// The muscles of muscles.toml, checked, their coordinates converted from mm to m.
    pub fn from_file(f: &MusclesFile) -> Result<Self, HandwheelError> {
        if f.muscle.len() != N_MUSCLES {
            return Err(HandwheelError::Asset {
                file: "muscles.toml".into(),
                message: format!("expected {N_MUSCLES} muscles, found {}", f.muscle.len()),
            });
        }
        let mut muscles = Vec::with_capacity(N_MUSCLES);
        for m in &f.muscle {
            let origin_body = Body::parse(&m.origin_body, &m.name)?;
            let insertion_body = Body::parse(&m.insertion_body, &m.name)?;
            if m.wraps_elbow && insertion_body != Body::Forearm {
                return Err(HandwheelError::Asset {
                    file: "muscles.toml".into(),
                    message: format!(
                        "muscle {}: only a muscle inserting on the forearm can wrap the elbow",
                        m.name
                    ),
                });
            }
            muscles.push(Muscle {
                name: m.name.clone(),
                full_name: m.full_name.clone(),
                fmax_n: positive("muscles.toml", &format!("{}.fmax_n", m.name), m.fmax_n)?,
                origin_body,
                origin_m: Vec3::from(m.origin_mm) * 1e-3,
                insertion_body,
                insertion_m: Vec3::from(m.insertion_mm) * 1e-3,
                wraps_elbow: m.wraps_elbow,
            });
        }
        Ok(Self {
            muscles,
            elbow_wrap_default: f.elbow_wrap.enabled,
            elbow_wrap_radius_m: positive("muscles.toml", "elbow_wrap.radius_mm", f.elbow_wrap.radius_mm)?
                * 1e-3,
        })
    }

    /// Maximum force of each muscle, Table 1 order (N).
    pub fn fmax(&self) -> [f64; N_MUSCLES] {
        std::array::from_fn(|i| self.muscles[i].fmax_n)
    }

    /// Short name of each muscle, Table 1 order.
    pub fn names(&self) -> [&str; N_MUSCLES] {
        std::array::from_fn(|i| self.muscles[i].name.as_str())
    }

    /// Index of the muscle with short name `name`, if there is one.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.muscles.iter().position(|m| m.name == name)
    }
}

/// Path of one muscle at one pose: its length, its length's derivative with respect to
/// each coordinate, and the points it passes (origin, tangent points if wrapped, insertion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MusclePath {
    /// Path length (m).
    pub length_m: f64,
    /// Derivative of the length with respect to each coordinate, chain order (m/rad).
    pub dl_dq: [f64; N_JOINTS],
    /// Points of the path in the torso frame (m); only the first `n_points` are used.
    pub points: [Vec3; 4],
    /// How many of `points` the path has: 2 if straight, 4 if wrapped.
    pub n_points: usize,
}

/// Lengths and moment arms of all muscles at one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleGeometry {
    /// The path of each muscle, Table 1 order.
    pub paths: [MusclePath; N_MUSCLES],
    /// Moment-arm matrix R (m), rows = coordinates (chain order), columns = muscles.
    pub moment_arms: [[f64; N_MUSCLES]; N_JOINTS],
}

impl MuscleGeometry {
    /// Geometry at `frames`; `elbow_wrap` switches the optional wrap on.
    pub fn new(set: &MuscleSet, frames: &ArmFrames, elbow_wrap: bool) -> Self {
        let paths: [MusclePath; N_MUSCLES] = std::array::from_fn(|i| {
            let m = &set.muscles[i];
            if elbow_wrap && m.wraps_elbow {
                wrapped_path(m, frames, set.elbow_wrap_radius_m)
            } else {
                straight_path(m, frames)
            }
        });
        let moment_arms = std::array::from_fn(|j| std::array::from_fn(|i| -paths[i].dl_dq[j]));
        Self { paths, moment_arms }
    }

    /// Length of each muscle, Table 1 order (m).
    pub fn lengths(&self) -> [f64; N_MUSCLES] {
        std::array::from_fn(|i| self.paths[i].length_m)
    }

    /// Lengthening velocities `ldot = -R^T qdot`.
    pub fn lengthening_velocities(&self, qd: &[f64; N_JOINTS]) -> [f64; N_MUSCLES] {
        std::array::from_fn(|i| -(0..N_JOINTS).map(|j| self.moment_arms[j][i] * qd[j]).sum::<f64>())
    }

    /// Joint torques of muscle forces, `T = R f` (N m).
    pub fn joint_torques(&self, forces: &[f64; N_MUSCLES]) -> [f64; N_JOINTS] {
        std::array::from_fn(|j| (0..N_MUSCLES).map(|i| self.moment_arms[j][i] * forces[i]).sum())
    }
}

/// Velocity per unit joint rate of a point fixed on `body`, for joint `j`.
fn point_rate(frames: &ArmFrames, body: Body, p: &Vec3, j: usize) -> Vec3 {
    let moves = match body {
        Body::Torso => false,
        Body::Humerus => j < 2,
        Body::Forearm => true,
    };
    if moves {
        frames.axes[j].cross(&(p - frames.joint_centre(j)))
    } else {
        Vec3::zeros()
    }
}

fn straight_path(m: &Muscle, frames: &ArmFrames) -> MusclePath {
    let a = m.origin_body.to_world(frames, &m.origin_m);
    let b = m.insertion_body.to_world(frames, &m.insertion_m);
    let d = b - a;
    let length = d.norm();
    let u = d / length;
    let dl_dq = std::array::from_fn(|j| {
        u.dot(&(point_rate(frames, m.insertion_body, &b, j) - point_rate(frames, m.origin_body, &a, j)))
    });
    MusclePath {
        length_m: length,
        dl_dq,
        points: [a, b, Vec3::zeros(), Vec3::zeros()],
        n_points: 2,
    }
}

/// A 2D path around the elbow circle: its length, the length's gradients with respect to
/// its two ends, and the tangent points (None for a straight segment).
struct Path2d {
    length: f64,
    grad_a: [f64; 2],
    grad_b: [f64; 2],
    tangents: Option<([f64; 2], [f64; 2])>,
}

/// The shortest path from `a` to `b` (2D, outside a circle of radius `r` at the origin)
/// that keeps the circle's posterior side (second coordinate < 0) under it. The straight
/// segment is kept when it already clears the circle on the posterior side.
fn posterior_wrap_2d(a: [f64; 2], b: [f64; 2], r: f64) -> Path2d {
    let sub = |p: [f64; 2], q: [f64; 2]| [p[0] - q[0], p[1] - q[1]];
    let norm = |p: [f64; 2]| p[0].hypot(p[1]);
    let unit = |p: [f64; 2]| {
        let n = norm(p);
        [p[0] / n, p[1] / n]
    };
    let ab = sub(b, a);
    let len_ab = norm(ab);
    // Closest point of the segment to the centre.
    let t = (-(a[0] * ab[0] + a[1] * ab[1]) / (len_ab * len_ab)).clamp(0.0, 1.0);
    let c = [a[0] + t * ab[0], a[1] + t * ab[1]];
    if norm(c) >= r && c[1] < 0.0 {
        let u = unit(ab);
        return Path2d {
            length: len_ab,
            grad_a: [-u[0], -u[1]],
            grad_b: u,
            tangents: None,
        };
    }
    let (na, nb) = (norm(a), norm(b));
    let alpha_a = a[1].atan2(a[0]);
    let alpha_b = b[1].atan2(b[0]);
    let beta_a = (r / na).min(1.0).acos();
    let beta_b = (r / nb).min(1.0).acos();
    let mut best: Option<(f64, f64, f64)> = None; // (length, theta_in, theta_out)
    for sigma in [1.0_f64, -1.0] {
        let theta_in = alpha_a + sigma * beta_a;
        let theta_out = alpha_b - sigma * beta_b;
        let sweep = (sigma * (theta_out - theta_in)).rem_euclid(std::f64::consts::TAU);
        let mid = theta_in + sigma * 0.5 * sweep;
        if mid.sin() >= 0.0 {
            continue; // this way round passes the anterior side
        }
        let length = (na * na - r * r).max(0.0).sqrt() + r * sweep + (nb * nb - r * r).max(0.0).sqrt();
        if best.is_none_or(|(l, _, _)| length < l) {
            best = Some((length, theta_in, theta_out));
        }
    }
    let (length, theta_in, theta_out) = best.expect("one way round the circle passes its posterior side");
    let t_in = [r * theta_in.cos(), r * theta_in.sin()];
    let t_out = [r * theta_out.cos(), r * theta_out.sin()];
    Path2d {
        length,
        grad_a: unit(sub(a, t_in)),
        grad_b: unit(sub(b, t_out)),
        tangents: Some((t_in, t_out)),
    }
}

/// Path over the elbow cylinder (axis = elbow axis through the elbow centre, fixed in the
/// humerus). In the humerus frame, the cylinder's cross-section plane has coordinates
/// (x - L1, z) and its axis is y; unrolled, the path is straight, so
/// `l = sqrt(L2d^2 + dy^2)`.
fn wrapped_path(m: &Muscle, frames: &ArmFrames, radius: f64) -> MusclePath {
    let a_w = m.origin_body.to_world(frames, &m.origin_m);
    let b_w = m.insertion_body.to_world(frames, &m.insertion_m);
    let rh_t = frames.humerus.transpose();
    let to_cyl = |p: &Vec3| rh_t * (p - frames.elbow);
    let (a, b) = (to_cyl(&a_w), to_cyl(&b_w));
    let Path2d {
        length: l2d,
        grad_a,
        grad_b,
        tangents,
    } = posterior_wrap_2d([a.x, a.z], [b.x, b.z], radius);
    let dy = b.y - a.y;
    let length = l2d.hypot(dy);
    // Velocities relative to the humerus (the cylinder's body), in humerus coordinates.
    let rel_rate = |body: Body, p: &Vec3, j: usize| {
        let mut v = point_rate(frames, body, p, j);
        if Body::Humerus.moving_joints().contains(&j) {
            v -= point_rate(frames, Body::Humerus, p, j);
        }
        rh_t * v
    };
    let dl_dq = std::array::from_fn(|j| {
        let va = rel_rate(m.origin_body, &a_w, j);
        let vb = rel_rate(m.insertion_body, &b_w, j);
        let dl2d = grad_a[0] * va.x + grad_a[1] * va.z + grad_b[0] * vb.x + grad_b[1] * vb.z;
        let ddy = vb.y - va.y;
        (l2d * dl2d + dy * ddy) / length
    });
    let mut points = [a_w, b_w, Vec3::zeros(), Vec3::zeros()];
    let mut n_points = 2;
    if let Some((t_in, t_out)) = tangents {
        // Tangent points at the axial height where the unrolled straight line meets them.
        let s_in = (a.x - t_in[0]).hypot(a.z - t_in[1]);
        let s_out = l2d - (b.x - t_out[0]).hypot(b.z - t_out[1]);
        let y_at = |s: f64| a.y + dy * s / l2d;
        let to_world = |p: [f64; 2], y: f64| frames.elbow + frames.humerus * Vec3::new(p[0], y, p[1]);
        points = [a_w, to_world(t_in, y_at(s_in)), to_world(t_out, y_at(s_out)), b_w];
        n_points = 4;
    }
    MusclePath {
        length_m: length,
        dl_dq,
        points,
        n_points,
    }
}
