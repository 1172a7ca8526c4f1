//! The robot's collision shapes as triangle meshes for the rasteriser: boxes, spheres,
//! cylinders and capsules (along their frame's z axis, as in the URDF) and mesh hulls
//! (their own faces), each placed in
//! its body's frame, corners counter-clockwise seen from outside.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::robot::{Origin, Shape};

/// Segments around a sphere's, cylinder's or capsule's axis.
pub const AROUND: usize = 16;
/// Segments from pole to pole of a sphere (each capsule cap gets half).
pub const POLE_TO_POLE: usize = 8;

/// Triangles in a body's frame (m).
pub type Triangles = Vec<[Point3<f64>; 3]>;

/// `shape` placed at `origin` in its body's frame.
pub fn tessellate(shape: &Shape, origin: &Origin) -> Triangles {
    let place = origin.isometry();
    let local = match *shape {
        Shape::Box { half_extents_m } => cuboid(half_extents_m),
        Shape::Sphere { radius_m } => capsule(radius_m, 0.0, true),
        Shape::Capsule { radius_m, length_m } => capsule(radius_m, length_m, true),
        Shape::Cylinder { radius_m, length_m } => capsule(radius_m, length_m, false),
        Shape::ConvexHull { ref hull } => hull
            .triangles()
            .into_iter()
            .map(|t| t.map(Point3::from))
            .collect(),
    };
    transform(&place, local)
}

fn transform(place: &Isometry3<f64>, tris: Triangles) -> Triangles {
    tris.into_iter().map(|t| t.map(|p| place * p)).collect()
}

/// A box of half-extents `h` centred on the origin: 12 triangles.
fn cuboid(h: [f64; 3]) -> Triangles {
    let corner = |sx: f64, sy: f64, sz: f64| Point3::new(sx * h[0], sy * h[1], sz * h[2]);
    let mut out = Vec::with_capacity(12);
    // Each face: its outward axis and two in-face axes (u × v = outward).
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let at = |a: f64, b: f64| {
                let mut s = [0.0; 3];
                s[axis] = sign;
                s[u] = a;
                s[v] = b * sign;
                corner(s[0], s[1], s[2])
            };
            let q = [at(-1.0, -1.0), at(1.0, -1.0), at(1.0, 1.0), at(-1.0, 1.0)];
            out.push([q[0], q[1], q[2]]);
            out.push([q[0], q[2], q[3]]);
        }
    }
    out
}

/// A cylinder of `radius_m` whose end-cap centres are `length_m` apart along z, closed
/// by hemispheres (`round`, a capsule; a sphere when the length is 0) or by flat discs.
fn capsule(radius_m: f64, length_m: f64, round: bool) -> Triangles {
    let half = 0.5 * length_m;
    let ring = |k: usize| {
        let a = std::f64::consts::TAU * k as f64 / AROUND as f64;
        Vector3::new(a.cos(), a.sin(), 0.0)
    };
    // Rows of points from the bottom to the top: latitude rings.
    let mut rows: Vec<Vec<Point3<f64>>> = Vec::new();
    let cap_rows = POLE_TO_POLE / 2;
    let row_at = |z: f64, r: f64| -> Vec<Point3<f64>> {
        (0..AROUND)
            .map(|k| Point3::from(ring(k) * r + Vector3::z() * z))
            .collect()
    };
    if round {
        for i in 0..=cap_rows {
            let lat = -std::f64::consts::FRAC_PI_2 * (1.0 - i as f64 / cap_rows as f64);
            rows.push(row_at(-half + radius_m * lat.sin(), radius_m * lat.cos()));
        }
        for i in 0..=cap_rows {
            let lat = std::f64::consts::FRAC_PI_2 * i as f64 / cap_rows as f64;
            rows.push(row_at(half + radius_m * lat.sin(), radius_m * lat.cos()));
        }
    } else {
        rows.push(row_at(-half, 0.0));
        rows.push(row_at(-half, radius_m));
        rows.push(row_at(half, radius_m));
        rows.push(row_at(half, 0.0));
    }
    let mut out = Vec::new();
    for pair in rows.windows(2) {
        let (lo, hi) = (&pair[0], &pair[1]);
        for k in 0..AROUND {
            let k1 = (k + 1) % AROUND;
            // Skip the triangles that collapse at a pole or on a zero-length side.
            if (lo[k] - lo[k1]).norm() > 1e-12 {
                out.push([lo[k], lo[k1], hi[k1]]);
            }
            if (hi[k] - hi[k1]).norm() > 1e-12 {
                out.push([lo[k], hi[k1], hi[k]]);
            }
        }
    }
    out.retain(|t| (t[1] - t[0]).cross(&(t[2] - t[0])).norm() > 1e-15);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Volume enclosed by a closed mesh (divergence theorem) and whether every face
    /// points away from the centroid `c`.
    fn volume_and_outward(tris: &Triangles, c: Point3<f64>) -> (f64, bool) {
        let mut v = 0.0;
        let mut outward = true;
        for t in tris {
            let (a, b, d) = (t[0] - c, t[1] - c, t[2] - c);
            v += a.dot(&b.cross(&d)) / 6.0;
            let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
            outward &= n.dot(&a) > 0.0;
        }
        (v, outward)
    }

    fn at_origin() -> Origin {
        Origin {
            xyz_m: [0.0; 3],
            rpy_rad: [0.0; 3],
        }
    }

    #[test]
    fn a_box_encloses_its_volume_with_outward_faces() {
        let tris = tessellate(
            &Shape::Box {
                half_extents_m: [0.1, 0.2, 0.3],
            },
            &at_origin(),
        );
        assert_eq!(tris.len(), 12);
        let (v, out) = volume_and_outward(&tris, Point3::origin());
        assert!((v - 0.2 * 0.4 * 0.6).abs() < 1e-12, "{v}");
        assert!(out);
    }

    #[test]
    fn round_shapes_approach_their_volume_from_below_with_outward_faces() {
        let r = 0.05;
        let sphere = tessellate(&Shape::Sphere { radius_m: r }, &at_origin());
        let (v, out) = volume_and_outward(&sphere, Point3::origin());
        let exact = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        assert!(out && v < exact && v > 0.85 * exact, "{v} vs {exact}");
        let cyl = tessellate(
            &Shape::Cylinder {
                radius_m: r,
                length_m: 0.2,
            },
            &at_origin(),
        );
        let (v, out) = volume_and_outward(&cyl, Point3::origin());
        // An inscribed 16-gon prism: (16/2π) sin(2π/16) of the circle's area.
        let n = AROUND as f64;
        let prism = 0.5 * n * (std::f64::consts::TAU / n).sin() * r * r * 0.2;
        assert!(out && (v - prism).abs() < 1e-12, "{v} vs {prism}");
    }

    #[test]
    fn the_origin_places_the_shape_in_the_body_frame() {
        let o = Origin {
            xyz_m: [0.0, 0.0, -0.2],
            rpy_rad: [0.0, std::f64::consts::FRAC_PI_2, 0.0],
        };
        let tris = tessellate(
            &Shape::Cylinder {
                radius_m: 0.01,
                length_m: 0.2,
            },
            &o,
        );
        // Pitched 90°: the axis lies along x, centred 0.2 m below the frame.
        let xs = tris.iter().flatten().map(|p| p.x);
        let (lo, hi) = xs.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
        assert!((lo + 0.1).abs() < 1e-9 && (hi - 0.1).abs() < 1e-9);
        assert!(
            tris.iter()
                .flatten()
                .all(|p| (p.z + 0.2).abs() <= 0.01 + 1e-9)
        );
    }
}
