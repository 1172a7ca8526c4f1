//! Mesh collision geometry: the STL or OBJ file a URDF `<mesh filename scale>` names,
//! read with `stl_io` or `tobj` and turned into the one convex hull the simulator, the
//! log and the video use for that collision element.
//!
//! A hull is what rapier (and Isaac Gym's and PyBullet's default) collide a mesh as; a
//! concave link (a U-shaped bracket) collides as its hull. Mass never comes from the mesh:
//! it comes from the link's `<inertial>`.

use std::path::{Path, PathBuf};

/// Minimum hull volume (m³): a hull thinner than this in every direction has no inside
/// to collide with (a flat or a line mesh). 1 mm³.
pub const MIN_HULL_VOLUME_M3: f64 = 1e-9;

/// A convex hull in its collision element's frame (m); faces wind counter-clockwise seen
/// from outside.
#[derive(Clone, Debug, PartialEq)]
pub struct Hull {
    pub points_m: Vec<[f64; 3]>,
    pub faces: Vec<[u32; 3]>,
}

/// A triangle soup (m).
pub type Triangles = Vec<[[f64; 3]; 3]>;

/// Where a URDF mesh filename points, for a URDF in folder `urdf_dir`:
/// - `package://PKG/REST`: `A/REST` for the nearest folder `A` at or above `urdf_dir` named
///   `PKG`, else `A/PKG/REST` for the nearest `A` that holds a folder `PKG` (the layout of a
///   ROS workspace and of a description package copied out of one), else `urdf_dir/REST`;
/// - `file://PATH` and absolute paths: as written;
/// - anything else: relative to `urdf_dir`.
pub fn resolve(filename: &str, urdf_dir: &Path) -> PathBuf {
    if let Some(rest) = filename.strip_prefix("package://") {
        let (pkg, sub) = rest.split_once('/').unwrap_or((rest, ""));
        for a in urdf_dir.ancestors() {
            if a.file_name().is_some_and(|n| n == pkg) {
                return a.join(sub);
            }
        }
        for a in urdf_dir.ancestors() {
            if a.join(pkg).is_dir() {
                return a.join(pkg).join(sub);
            }
        }
        return urdf_dir.join(sub);
    }
    if let Some(p) = filename.strip_prefix("file://") {
        return PathBuf::from(p);
    }
    let p = Path::new(filename);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        urdf_dir.join(p)
    }
}

/// The mesh formats read, by lower-case extension.
const FORMATS: [&str; 2] = ["stl", "obj"];

/// Reads an STL (binary or ASCII) or OBJ file into triangles scaled by `scale` per axis.
/// The error is a phrase about the file (the caller names the link).
pub fn read(path: &Path, scale: [f64; 3]) -> Result<Triangles, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read it ({e})"))?;
    read_bytes(&bytes, &ext, scale)
}

/// [`read`] for a file's bytes and its lower-case extension.
pub fn read_bytes(bytes: &[u8], ext: &str, scale: [f64; 3]) -> Result<Triangles, String> {
    let tris = match ext {
        "stl" => read_stl(bytes)?,
        "obj" => read_obj(bytes)?,
        "dae" => {
            return Err(
                "COLLADA (.dae) meshes are not read; export the collision mesh as \
                        STL or OBJ"
                    .into(),
            );
        }
        _ => {
            return Err(format!(
                "unknown mesh format '.{ext}' (allowed: {})",
                FORMATS.join(", ")
            ));
        }
    };
    if tris.is_empty() {
        return Err("the mesh has no triangles".into());
    }
    let scaled: Triangles = tris
        .iter()
        .map(|t| t.map(|v| [v[0] * scale[0], v[1] * scale[1], v[2] * scale[2]]))
        .collect();
    if scaled.iter().flatten().flatten().any(|c| !c.is_finite()) {
        return Err("the mesh has a coordinate that is not finite".into());
    }
    Ok(scaled)
}

fn read_stl(bytes: &[u8]) -> Result<Triangles, String> {
    let mesh = stl_io::read_stl(&mut std::io::Cursor::new(bytes))
        .map_err(|e| format!("not a readable STL file ({e})"))?;
    let v = |i: usize| {
        let p = mesh.vertices[i].0;
        [p[0] as f64, p[1] as f64, p[2] as f64]
    };
    Ok(mesh
        .faces
        .iter()
        .map(|f| [v(f.vertices[0]), v(f.vertices[1]), v(f.vertices[2])])
        .collect())
}

fn read_obj(bytes: &[u8]) -> Result<Triangles, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    // Materials are for looks; a collision mesh's `mtllib` is not opened.
    let no_materials = |_: &Path| Ok((Vec::new(), Default::default()));
    let (models, _) = tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &options, no_materials)
        .map_err(|e| format!("not a readable OBJ file ({e})"))?;
    let mut tris = Triangles::new();
    for m in &models {
        let p = &m.mesh.positions;
        let v = |i: u32| {
            let i = i as usize * 3;
            [p[i] as f64, p[i + 1] as f64, p[i + 2] as f64]
        };
        for f in m.mesh.indices.chunks_exact(3) {
            tris.push([v(f[0]), v(f[1]), v(f[2])]);
        }
    }
    Ok(tris)
}

/// The convex hull of the triangles' corners (parry's quickhull); an error when the
/// points span no volume.
pub fn hull(tris: &Triangles) -> Result<Hull, String> {
    hull_of(&corners(tris))
}

/// The triangles' corners as parry points.
fn corners(tris: &Triangles) -> Vec<rapier3d::parry::math::Vector3> {
    use rapier3d::parry::math::Vector3;
    tris.iter()
        .flatten()
        .map(|p| Vector3::new(p[0] as f32, p[1] as f32, p[2] as f32))
        .collect()
}

/// The convex hull of `points`, checked to have a volume.
fn hull_of(points: &[rapier3d::parry::math::Vector3]) -> Result<Hull, String> {
    let (vertices, faces) = rapier3d::parry::transformation::try_convex_hull(points)
        .map_err(|e| format!("no convex hull of its points ({e:?}): the mesh is flat or a line"))?;
    if rapier3d::parry::shape::ConvexPolyhedron::from_convex_mesh(vertices.clone(), &faces)
        .is_none()
    {
        return Err("its convex hull is degenerate (no polyhedron with volume)".into());
    }
    let h = Hull {
        points_m: vertices
            .iter()
            .map(|v| [v.x as f64, v.y as f64, v.z as f64])
            .collect(),
        faces,
    };
    let vol = volume_m3(&h.triangles());
    if vol.is_nan() || vol <= MIN_HULL_VOLUME_M3 {
        return Err(format!(
            "its convex hull has no volume ({vol:.3e} m^3, at least {MIN_HULL_VOLUME_M3:e}): \
             the mesh is flat or a line"
        ));
    }
    Ok(h)
}

/// Voxels along the longest side when a mesh is split into convex parts.
pub const DECOMPOSITION_RESOLUTION: u32 = 64;

/// Runs `f`, turning a panic inside it into its message, without the default hook printing
/// it (the caller reports it as an error). The hook is swapped for the call under a lock;
/// a panic on another thread meanwhile is not printed either.
fn quiet_catch<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    static HOOK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _lock = HOOK.lock().unwrap_or_else(|e| e.into_inner());
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(hook);
    out.map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "a panic without a message".into())
    })
}

/// A concave mesh as convex parts (parry's V-HACD: voxelised at
/// [`DECOMPOSITION_RESOLUTION`], split while a part's concavity exceeds parry's default,
/// each part the hull of the mesh's own triangles inside it), at most `max_parts`. A part
/// with no volume (a sliver) is dropped; an error when none is left.
pub fn decompose(tris: &Triangles, max_parts: u32) -> Result<Vec<Hull>, String> {
    use rapier3d::parry::transformation::vhacd::{VHACD, VHACDParameters};
    let points = corners(tris);
    let indices: Vec<[u32; 3]> = (0..tris.len() as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    let params = VHACDParameters {
        resolution: DECOMPOSITION_RESOLUTION,
        max_convex_hulls: max_parts,
        ..VHACDParameters::default()
    };
    // parry's V-HACD unwraps a convex hull it cannot build (a degenerate part, found by
    // fuzzing a mesh with one vertex at −2.5e38 m): that is this mesh's error, not a crash.
    let hulls = quiet_catch(|| {
        VHACD::decompose(&params, &points, &indices, true)
            .compute_exact_convex_hulls(&points, &indices)
    })
    .map_err(|why| {
        format!("its convex decomposition failed ({why}); check the mesh for stray vertices")
    })?;
    let parts: Vec<Hull> = hulls
        .into_iter()
        .filter_map(|(pts, _)| hull_of(&pts).ok())
        .collect();
    if parts.is_empty() {
        return Err(
            "its convex decomposition has no part with volume: the mesh is flat or a line".into(),
        );
    }
    Ok(merge_to(parts, max_parts.max(1) as usize))
}

/// Merges parts pairwise, each time the pair whose joint hull adds the least volume, until
/// at most `max` are left. (parry's V-HACD splits to a depth that can give up to twice
/// `max_convex_hulls` parts, and leaves the merge to its caller.)
fn merge_to(mut parts: Vec<Hull>, max: usize) -> Vec<Hull> {
    let vol = |h: &Hull| volume_m3(&h.triangles());
    let joint = |a: &Hull, b: &Hull| {
        let pts: Vec<rapier3d::parry::math::Vector3> = a
            .points_m
            .iter()
            .chain(&b.points_m)
            .map(|p| rapier3d::parry::math::Vector3::new(p[0] as f32, p[1] as f32, p[2] as f32))
            .collect();
        hull_of(&pts).expect("the hull of two hulls with volume has volume")
    };
    while parts.len() > max {
        let mut best: Option<(f64, usize, usize, Hull)> = None;
        for i in 0..parts.len() {
            for j in i + 1..parts.len() {
                let h = joint(&parts[i], &parts[j]);
                let added = vol(&h) - vol(&parts[i]) - vol(&parts[j]);
                if best.as_ref().is_none_or(|b| added < b.0) {
                    best = Some((added, i, j, h));
                }
            }
        }
        let (_, i, j, h) = best.expect("two parts or more");
        parts.swap_remove(j);
        parts[i] = h;
    }
    parts
}

impl Hull {
    /// The hull's faces as triangles.
    pub fn triangles(&self) -> Triangles {
        self.faces
            .iter()
            .map(|f| f.map(|i| self.points_m[i as usize]))
            .collect()
    }
}

/// Enclosed volume of a closed triangle mesh (m³): the sum of the signed tetrahedra each
/// face makes with the origin (divergence theorem); positive for outward-wound faces.
pub fn volume_m3(tris: &Triangles) -> f64 {
    tris.iter()
        .map(|[a, b, c]| {
            let cross = [
                b[1] * c[2] - b[2] * c[1],
                b[2] * c[0] - b[0] * c[2],
                b[0] * c[1] - b[1] * c[0],
            ];
            (a[0] * cross[0] + a[1] * cross[1] + a[2] * cross[2]) / 6.0
        })
        .sum()
}

/// Axis-aligned bounds (min, max) of the triangles' corners (m).
pub fn bounds_m(tris: &Triangles) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in tris.iter().flatten() {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit-free axis-aligned box as 12 outward triangles.
    fn box_tris(h: [f64; 3]) -> Triangles {
        let c = |i: usize| {
            [
                if i & 1 == 0 { -h[0] } else { h[0] },
                if i & 2 == 0 { -h[1] } else { h[1] },
                if i & 4 == 0 { -h[2] } else { h[2] },
            ]
        };
        // Faces as corner quads, counter-clockwise from outside.
        let quads = [
            [0, 2, 3, 1], // -z
            [4, 5, 7, 6], // +z
            [0, 1, 5, 4], // -y
            [2, 6, 7, 3], // +y
            [0, 4, 6, 2], // -x
            [1, 3, 7, 5], // +x
        ];
        quads
            .iter()
            .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
            .collect()
    }

    #[test]
    fn box_volume_is_the_product_of_its_sides() {
        let t = box_tris([0.1, 0.2, 0.3]);
        assert!((volume_m3(&t) - 0.2 * 0.4 * 0.6).abs() < 1e-12);
        assert_eq!(bounds_m(&t), ([-0.1, -0.2, -0.3], [0.1, 0.2, 0.3]));
    }

    #[test]
    fn hull_of_a_box_has_its_volume_and_8_corners() {
        let t = box_tris([0.1, 0.2, 0.3]);
        let h = hull(&t).unwrap();
        assert_eq!(h.points_m.len(), 8);
        let v = volume_m3(&h.triangles());
        assert!((v / 0.048 - 1.0).abs() < 1e-5, "{v}");
    }

    /// The box from `lo` to `hi` as 12 outward triangles.
    fn offset_box(lo: [f64; 3], hi: [f64; 3]) -> Triangles {
        let half = [0, 1, 2].map(|k| (hi[k] - lo[k]) / 2.0);
        box_tris(half)
            .into_iter()
            .map(|t| t.map(|p| [0, 1, 2].map(|k| p[k] + (lo[k] + hi[k]) / 2.0)))
            .collect()
    }

    /// Inside a hull (every face's outward normal sees the point behind it).
    fn contains(h: &Hull, p: [f64; 3]) -> bool {
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        h.triangles().iter().all(|[a, b, c]| {
            let (u, v, w) = (sub(*b, *a), sub(*c, *a), sub(p, *a));
            let n = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            n[0] * w[0] + n[1] * w[1] + n[2] * w[2] <= 0.0
        })
    }

    #[test]
    fn a_u_shaped_mesh_splits_into_parts_that_leave_its_notch_empty() {
        // A base 0.2 × 0.1 × 0.04 and two uprights 0.04 × 0.1 × 0.16: 0.00208 m³, against
        // 0.004 m³ for its hull, whose inside includes the notch between the uprights.
        let mut u = offset_box([-0.1, -0.05, -0.1], [0.1, 0.05, -0.06]);
        u.extend(offset_box([-0.1, -0.05, -0.06], [-0.06, 0.05, 0.1]));
        u.extend(offset_box([0.06, -0.05, -0.06], [0.1, 0.05, 0.1]));
        assert!((volume_m3(&u) - 0.00208).abs() < 1e-12);
        let notch = [0.0, 0.0, 0.05];
        assert!(contains(&hull(&u).unwrap(), notch));
        let parts = decompose(&u, 16).unwrap();
        assert!(parts.len() >= 3, "{} parts", parts.len());
        assert!(
            parts.iter().all(|h| !contains(h, notch)),
            "a part fills the notch"
        );
        let vol: f64 = parts.iter().map(|h| volume_m3(&h.triangles())).sum();
        assert!((vol / 0.00208 - 1.0).abs() < 0.1, "{vol}");
        // Together the parts reach the mesh's bounds, and no further.
        let all: Triangles = parts.iter().flat_map(Hull::triangles).collect();
        let ((lo, hi), (ulo, uhi)) = (bounds_m(&all), bounds_m(&u));
        for k in 0..3 {
            assert!(
                (lo[k] - ulo[k]).abs() < 2e-3 && (hi[k] - uhi[k]).abs() < 2e-3,
                "{lo:?} {hi:?}"
            );
        }
        // At most the parts asked for: two parts merge into the hull of the whole U, or of
        // an upright with the base and the other upright.
        let two = decompose(&u, 2).unwrap();
        assert_eq!(two.len(), 2);
        let one = decompose(&u, 1).unwrap();
        assert_eq!(one.len(), 1);
        let v1 = volume_m3(&one[0].triangles());
        assert!((v1 / 0.004 - 1.0).abs() < 0.01, "{v1}");
    }

    #[test]
    fn a_flat_mesh_has_no_hull() {
        let t = vec![[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]];
        assert!(hull(&t).is_err());
    }

    #[test]
    fn package_urls_find_the_package_folder() {
        let dir = std::env::temp_dir().join(format!("rhyloc-mesh-{}", std::process::id()));
        let urdf_dir = dir.join("a1_description").join("urdf");
        std::fs::create_dir_all(&urdf_dir).unwrap();
        assert_eq!(
            resolve("package://a1_description/meshes/trunk.stl", &urdf_dir),
            dir.join("a1_description/meshes/trunk.stl")
        );
        assert_eq!(
            resolve("meshes/x.obj", &urdf_dir),
            urdf_dir.join("meshes/x.obj")
        );
        assert_eq!(
            resolve("file:///tmp/x.stl", &urdf_dir),
            PathBuf::from("/tmp/x.stl")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
