//! The trunk frame rhyloc uses (x forward, y left, z up, as REP 103 and every bundled
//! robot) and a URDF base frame whose axes point elsewhere (PyBullet's Laikago: z forward,
//! y up), named by which of its axes point forward and up.

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// One of the six signed coordinate axes of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axis {
    #[serde(rename = "+x")]
    PosX,
    #[serde(rename = "-x")]
    NegX,
    #[serde(rename = "+y")]
    PosY,
    #[serde(rename = "-y")]
    NegY,
    #[serde(rename = "+z")]
    PosZ,
    #[serde(rename = "-z")]
    NegZ,
}

/// All six, in the order [`Axis::nearest`] breaks ties.
pub const AXES: [Axis; 6] = [
    Axis::PosX,
    Axis::NegX,
    Axis::PosY,
    Axis::NegY,
    Axis::PosZ,
    Axis::NegZ,
];

impl Axis {
    /// The unit vector.
    pub fn vector(self) -> Vector3<f64> {
        match self {
            Axis::PosX => Vector3::x(),
            Axis::NegX => -Vector3::x(),
            Axis::PosY => Vector3::y(),
            Axis::NegY => -Vector3::y(),
            Axis::PosZ => Vector3::z(),
            Axis::NegZ => -Vector3::z(),
        }
    }

    /// `+x`, `-z`, … (as the profile writes it).
    pub fn name(self) -> &'static str {
        match self {
            Axis::PosX => "+x",
            Axis::NegX => "-x",
            Axis::PosY => "+y",
            Axis::NegY => "-y",
            Axis::PosZ => "+z",
            Axis::NegZ => "-z",
        }
    }

    /// The axis nearest to `v` and the cosine of the angle between them (0 for a zero `v`).
    pub fn nearest(v: &Vector3<f64>) -> (Axis, f64) {
        let n = v.norm();
        let cos = |a: Axis| if n > 0.0 { a.vector().dot(v) / n } else { 0.0 };
        let best = AXES
            .into_iter()
            .max_by(|a, b| cos(*a).total_cmp(&cos(*b)))
            .expect("six axes");
        (best, cos(best))
    }
}

/// Which of a URDF base frame's axes point forward and up; left is up × forward.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseAxes {
    pub forward: Axis,
    pub up: Axis,
}

impl BaseAxes {
    /// rhyloc's own: x forward, z up.
    pub const STANDARD: BaseAxes = BaseAxes {
        forward: Axis::PosX,
        up: Axis::PosZ,
    };

    /// Whether forward and up are perpendicular (they must be).
    pub fn is_valid(&self) -> bool {
        self.forward.vector().dot(&self.up.vector()) == 0.0
    }

    /// The rotation taking a vector in the URDF base frame to rhyloc's trunk frame:
    /// its rows are the base frame's forward, left and up axes.
    pub fn to_trunk(&self) -> Rotation3<f64> {
        let f = self.forward.vector();
        let u = self.up.vector();
        let l = u.cross(&f);
        Rotation3::from_matrix_unchecked(Matrix3::from_rows(&[
            f.transpose(),
            l.transpose(),
            u.transpose(),
        ]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laikagos_frame_maps_forward_left_up_to_x_y_z() {
        // PyBullet's Laikago: z forward, y up, so x is left (y × z).
        let b = BaseAxes {
            forward: Axis::PosZ,
            up: Axis::PosY,
        };
        let r = b.to_trunk();
        assert!((r * Vector3::z() - Vector3::x()).norm() < 1e-15);
        assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-15);
        assert!((r * Vector3::y() - Vector3::z()).norm() < 1e-15);
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-15);
        assert_eq!(BaseAxes::STANDARD.to_trunk(), Rotation3::identity());
        assert!(
            !BaseAxes {
                forward: Axis::PosY,
                up: Axis::NegY
            }
            .is_valid()
        );
    }

    #[test]
    fn the_nearest_axis_of_a_tilted_vector() {
        let (a, c) = Axis::nearest(&Vector3::new(0.1, -0.05, -0.9));
        assert_eq!(a, Axis::NegZ);
        assert!(c > 0.99);
        assert_eq!(Axis::nearest(&Vector3::zeros()).1, 0.0);
    }
}
