//! The arm's segments (paper Table 2) in SI units, and the forearm as one rigid body
//! (ulna + radius: no pronation or supination, Sec. 2.1).

use super::anatomy::Anatomy;
use super::assets::{ArmFile, SegmentFile};
use super::positive;
use crate::math::{Mat3, Vec3};
use crate::HandwheelError;

/// A rigid segment: mass, centre of mass on the bone's x axis, principal inertia about
/// the centre of mass in the bone frame (x along the bone).
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Length along the bone's x axis from the proximal joint centre (m).
    pub length_m: f64,
    /// Distance of the centre of mass from the proximal joint centre along the bone's x
    /// axis (m).
    pub com_from_proximal_m: f64,
    /// Principal moments of inertia (xx, yy, zz) about the centre of mass in the bone frame
    /// (kg m^2).
    pub inertia_com_kg_m2: Vec3,
}

impl Segment {
    fn from_file(name: &str, s: &SegmentFile, unit: f64) -> Result<Self, HandwheelError> {
        let file = "arm.toml";
        positive(file, &format!("{name}.mass_kg"), s.mass_kg)?;
        positive(file, &format!("{name}.length_m"), s.length_m)?;
        for (i, v) in s.inertia_xx_yy_zz.iter().enumerate() {
            positive(file, &format!("{name}.inertia_xx_yy_zz[{i}]"), *v)?;
        }
        if !(0.0..=s.length_m).contains(&s.com_from_proximal_m) {
            return Err(HandwheelError::Asset {
                file: file.into(),
                message: format!("`{name}.com_from_proximal_m` must lie on the bone"),
            });
        }
        Ok(Self {
            mass_kg: s.mass_kg,
            length_m: s.length_m,
            com_from_proximal_m: s.com_from_proximal_m,
            inertia_com_kg_m2: Vec3::from(s.inertia_xx_yy_zz) * unit,
        })
    }

    /// Centre of mass in the bone frame.
    pub fn com_local(&self) -> Vec3 {
        Vec3::new(self.com_from_proximal_m, 0.0, 0.0)
    }

    /// Inertia tensor about the centre of mass in the bone frame.
    pub fn inertia_local(&self) -> Mat3 {
        Mat3::from_diagonal(&self.inertia_com_kg_m2)
    }

    /// Two segments on the same x axis, joined rigidly (parallel-axis theorem).
    pub fn combine(a: &Segment, b: &Segment) -> Segment {
        let m = a.mass_kg + b.mass_kg;
        let c = (a.mass_kg * a.com_from_proximal_m + b.mass_kg * b.com_from_proximal_m) / m;
        let shift = |s: &Segment| {
            let d = s.com_from_proximal_m - c;
            s.inertia_com_kg_m2 + Vec3::new(0.0, s.mass_kg * d * d, s.mass_kg * d * d)
        };
        Segment {
            mass_kg: m,
            length_m: a.length_m.max(b.length_m),
            com_from_proximal_m: c,
            inertia_com_kg_m2: shift(a) + shift(b),
        }
    }
}

/// The arm: humerus, forearm (ulna + radius), hand; gravity. The paper's arm is Table 2's
/// segments; the anatomical arm ([`Self::anatomy`]) has MoBL-ARMS's skeleton instead, and
/// the Table 2 segments are then unused.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel {
    /// The humerus (upper arm), Table 2.
    pub humerus: Segment,
    /// The forearm: Table 2's ulna and radius joined into one rigid body.
    pub forearm: Segment,
    /// The hand, Table 2; it rides on the rim, so the wheel model carries its mass and
    /// inertia.
    pub hand: Segment,
    /// Gravitational acceleration, acting along torso -Z (m/s^2).
    pub gravity_m_s2: f64,
    /// The unit of Table 2's inertia column as read here (kg m^2; see arm.toml).
    pub inertia_unit_kg_m2: f64,
    /// Gravity in the torso frame (m/s^2): along -Z for the paper's upright torso, tilted
    /// back by the seat's recline for the anatomical arm's.
    pub gravity_torso_m_s2: Vec3,
    /// The anatomical arm's skeleton; `None` for the paper's arm.
    pub anatomy: Option<Box<Anatomy>>,
}

impl ArmModel {
    /// The arm of arm.toml, checked, with ulna and radius joined into the forearm.
    pub fn from_file(f: &ArmFile) -> Result<Self, HandwheelError> {
        let unit = positive("arm.toml", "inertia_unit_kg_m2", f.inertia_unit_kg_m2)?;
        let ulna = Segment::from_file("ulna", &f.ulna, unit)?;
        let radius = Segment::from_file("radius", &f.radius, unit)?;
        Ok(Self {
            humerus: Segment::from_file("humerus", &f.humerus, unit)?,
            forearm: Segment::combine(&ulna, &radius),
            hand: Segment::from_file("hand", &f.hand, unit)?,
            gravity_m_s2: positive("arm.toml", "gravity_m_s2", f.gravity_m_s2)?,
            inertia_unit_kg_m2: unit,
            gravity_torso_m_s2: Vec3::new(0.0, 0.0, -f.gravity_m_s2),
            anatomy: None,
        })
    }

    /// The anatomical arm's skeleton, if this is that arm.
    pub fn anatomy(&self) -> Option<&Anatomy> {
        self.anatomy.as_deref()
    }

    /// Upper-arm length: shoulder centre to elbow centre.
    pub fn upper_length_m(&self) -> f64 {
        match self.anatomy() {
            Some(a) => a.upper_length_m,
            None => self.humerus.length_m,
        }
    }

    /// Forearm length: elbow centre to wrist centre.
    pub fn forearm_length_m(&self) -> f64 {
        match self.anatomy() {
            Some(a) => a.forearm_length_m,
            None => self.forearm.length_m,
        }
    }

    /// Gravity vector in the torso frame.
    pub fn gravity(&self) -> Vec3 {
        self.gravity_torso_m_s2
    }
}
