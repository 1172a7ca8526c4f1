//! Volume, centroid and inertia of collision shapes at uniform density, for links whose
//! URDF gives a mass but no inertia (profile `inertia_from_collision`): PyBullet's default
//! (its URDF importer recomputes inertia from the collision shapes unless told to use the
//! file's) and MuJoCo's `inertiafromgeom`.

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::model::Shape;

/// A solid's volume (m³), centroid and inertia about the centroid at density 1 (m⁵), in
/// the frame its parts were given in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitSolid {
    pub volume_m3: f64,
    pub centroid_m: Vector3<f64>,
    pub inertia: Matrix3<f64>,
}

/// The point-mass term m(|c|² I − c cᵀ) of the parallel-axis theorem.
fn parallel_axis(m: f64, c: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * c.dot(c) - c * c.transpose()) * m
}

/// One shape in its own frame (capsules and cylinders along z).
pub fn of_shape(shape: &Shape) -> UnitSolid {
    use std::f64::consts::PI;
    let diag = |v: f64, i: [f64; 3]| UnitSolid {
        volume_m3: v,
        centroid_m: Vector3::zeros(),
        inertia: Matrix3::from_diagonal(&Vector3::from(i)),
    };
    match shape {
        Shape::Box { half_extents_m: h } => {
            let [a, b, c] = h.map(|x| 2.0 * x);
            let v = a * b * c;
            diag(
                v,
                [
                    v * (b * b + c * c) / 12.0,
                    v * (a * a + c * c) / 12.0,
                    v * (a * a + b * b) / 12.0,
                ],
            )
        }
        Shape::Sphere { radius_m: r } => {
            let v = 4.0 / 3.0 * PI * r.powi(3);
            let i = 0.4 * v * r * r;
            diag(v, [i, i, i])
        }
        Shape::Cylinder {
            radius_m: r,
            length_m: h,
        } => {
            let v = PI * r * r * h;
            let perp = v * (3.0 * r * r + h * h) / 12.0;
            diag(v, [perp, perp, 0.5 * v * r * r])
        }
        Shape::Capsule {
            radius_m: r,
            length_m: h,
        } => {
            // A cylinder and two hemispheres whose centroids sit 3r/8 beyond its ends.
            let vc = PI * r * r * h;
            let vs = 4.0 / 3.0 * PI * r.powi(3);
            let axial = 0.5 * vc * r * r + 0.4 * vs * r * r;
            let perp = vc * (3.0 * r * r + h * h) / 12.0
                + vs * (0.4 * r * r + h * h / 4.0 + 3.0 * h * r / 8.0);
            diag(vc + vs, [perp, perp, axial])
        }
        Shape::ConvexHull { hull } => of_triangles(
            hull.faces
                .iter()
                .map(|f| f.map(|i| Vector3::from(hull.points_m[i as usize]))),
        ),
    }
}

/// A closed triangle mesh, faces wound counter-clockwise seen from outside: the signed
/// tetrahedra from the origin (Tonon 2004; Eberly, "Polyhedral Mass Properties").
fn of_triangles(faces: impl Iterator<Item = [Vector3<f64>; 3]>) -> UnitSolid {
    let mut volume = 0.0;
    let mut first = Vector3::zeros();
    // Covariance ∫ r rᵀ dV.
    let mut cov = Matrix3::zeros();
    for [a, b, c] in faces {
        let v = a.dot(&b.cross(&c)) / 6.0;
        let s = a + b + c;
        volume += v;
        first += s * (v / 4.0);
        cov += (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose())
            * (v / 20.0);
    }
    let centroid = if volume > 0.0 {
        first / volume
    } else {
        Vector3::zeros()
    };
    let about_origin = Matrix3::identity() * cov.trace() - cov;
    UnitSolid {
        volume_m3: volume,
        centroid_m: centroid,
        inertia: about_origin - parallel_axis(volume, &centroid),
    }
}

/// Shapes placed in one frame, as one solid of uniform density; `None` when they have no
/// volume.
pub fn of_placed(parts: &[(Shape, Isometry3<f64>)]) -> Option<UnitSolid> {
    let mut volume = 0.0;
    let mut first = Vector3::zeros();
    let mut about_origin = Matrix3::zeros();
    for (shape, pose) in parts {
        let s = of_shape(shape);
        let r = pose.rotation.to_rotation_matrix();
        let c = pose * nalgebra::Point3::from(s.centroid_m);
        volume += s.volume_m3;
        first += c.coords * s.volume_m3;
        about_origin +=
            r.matrix() * s.inertia * r.matrix().transpose() + parallel_axis(s.volume_m3, &c.coords);
    }
    if volume.is_nan() || volume <= 0.0 {
        return None;
    }
    let centroid = first / volume;
    Some(UnitSolid {
        volume_m3: volume,
        centroid_m: centroid,
        inertia: about_origin - parallel_axis(volume, &centroid),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::mesh::Hull;
    use std::sync::Arc;

    /// A box as a hull of 8 corners and 12 outward triangles.
    fn box_hull(h: [f64; 3]) -> Shape {
        let points_m: Vec<[f64; 3]> = (0..8)
            .map(|i| {
                let s = |b: usize| if i >> b & 1 == 1 { 1.0 } else { -1.0 };
                [s(0) * h[0], s(1) * h[1], s(2) * h[2]]
            })
            .collect();
        // Each face of the cube as two triangles, counter-clockwise from outside.
        let quads = [
            [0, 4, 6, 2], // −x
            [1, 3, 7, 5], // +x
            [0, 1, 5, 4], // −y
            [2, 6, 7, 3], // +y
            [0, 2, 3, 1], // −z
            [4, 5, 7, 6], // +z
        ];
        let faces = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        Shape::ConvexHull {
            hull: Arc::new(Hull { points_m, faces }),
        }
    }

    #[test]
    fn a_hull_of_a_box_has_the_boxs_analytic_inertia() {
        let h = [0.2, 0.05, 0.1];
        let analytic = of_shape(&Shape::Box { half_extents_m: h });
        let hull = of_shape(&box_hull(h));
        // 0.4 × 0.1 × 0.2 m: V = 0.008, Ixx = V (0.1² + 0.2²) / 12.
        assert!((analytic.volume_m3 - 0.008).abs() < 1e-15);
        assert!((analytic.inertia[(0, 0)] - 0.008 * 0.05 / 12.0).abs() < 1e-15);
        assert!((hull.volume_m3 - analytic.volume_m3).abs() < 1e-15);
        assert!(hull.centroid_m.norm() < 1e-15);
        assert!((hull.inertia - analytic.inertia).norm() < 1e-15);
    }

    #[test]
    fn two_spheres_apart_follow_the_parallel_axis_theorem() {
        let s = Shape::Sphere { radius_m: 0.1 };
        let at = |x: f64| Isometry3::translation(x, 0.0, 0.0);
        let two = of_placed(&[(s.clone(), at(-0.3)), (s.clone(), at(0.3))]).unwrap();
        let one = of_shape(&s);
        assert!((two.volume_m3 - 2.0 * one.volume_m3).abs() < 1e-15);
        assert!(two.centroid_m.norm() < 1e-15);
        // About y: two spheres' own 0.4 V r² each, plus V · 0.3² each.
        let want_yy = 2.0 * (one.inertia[(1, 1)] + one.volume_m3 * 0.09);
        assert!((two.inertia[(1, 1)] - want_yy).abs() < 1e-15);
        assert!((two.inertia[(0, 0)] - 2.0 * one.inertia[(0, 0)]).abs() < 1e-15);
    }

    #[test]
    fn a_long_capsule_tends_to_its_cylinder_and_a_zero_length_one_is_a_sphere() {
        let cap = of_shape(&Shape::Capsule {
            radius_m: 0.1,
            length_m: 0.0,
        });
        let sph = of_shape(&Shape::Sphere { radius_m: 0.1 });
        assert!((cap.inertia - sph.inertia).norm() < 1e-15);
        let (r, h) = (0.01, 10.0);
        let cap = of_shape(&Shape::Capsule {
            radius_m: r,
            length_m: h,
        });
        let cyl = of_shape(&Shape::Cylinder {
            radius_m: r,
            length_m: h,
        });
        assert!((cap.inertia[(0, 0)] / cyl.inertia[(0, 0)] - 1.0).abs() < 1e-2);
    }
}
