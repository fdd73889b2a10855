//! Which bound of a box `lower <= x <= upper` a variable sits on: the one encoding of an
//! active set, shared by the box QP of torque sharing, the active-set solver of force
//! sharing and the reading of clarabel's interior-point answer.

/// Where a variable is relative to its box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Bound {
    /// Strictly inside: its gradient component is zero.
    #[default]
    Free,
    /// At its lower bound.
    Lower,
    /// At its upper bound.
    Upper,
}

impl Bound {
    /// The three, in the order a search over active sets enumerates them.
    pub const ALL: [Bound; 3] = [Bound::Free, Bound::Upper, Bound::Lower];

    /// Where `s` is relative to the unit box [0, 1] (an activation).
    pub fn of_unit(s: f64) -> Bound {
        Self::of_box(s, 0.0, 1.0)
    }

    /// Where `s` is relative to the box [`lower`, `upper`].
    pub fn of_box(s: f64, lower: f64, upper: f64) -> Bound {
        if s <= lower {
            Bound::Lower
        } else if s >= upper {
            Bound::Upper
        } else {
            Bound::Free
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Bound;

    #[test]
    fn the_unit_box_classifies_its_ends_as_bounds() {
        assert_eq!(Bound::of_unit(-0.1), Bound::Lower);
        assert_eq!(Bound::of_unit(0.0), Bound::Lower);
        assert_eq!(Bound::of_unit(0.5), Bound::Free);
        assert_eq!(Bound::of_unit(1.0), Bound::Upper);
    }
}
