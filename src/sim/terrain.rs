//! Ground shapes and the height of the ground under a point.
//!
//! World frame: z up. Flat ground is the plane z = 0 (a rapier half-space). Hills are a
//! rapier heightfield of fractal Perlin noise (mapping in [`TerrainConfig`]); one grid is
//! generated per seed and shared (`Arc`) by every world that uses it, so a thousand
//! environments cost one heightfield of memory.

use std::sync::Arc;

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rapier3d::parry::utils::Array2;
use rapier3d::prelude::*;

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::settings::check_range;

/// Which ground to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TerrainKind {
    Flat,
    Hills,
}

impl std::str::FromStr for TerrainKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::settings::from_name("terrain", s)
    }
}

/// The hills heightfield (docs/spec.md §3). Height at (x, y) in metres:
///
/// h(x, y) = amplitude_m · Σ_{o<octaves} roughness^o · perlin(f_o·x, f_o·y) / Σ_{o<octaves} roughness^o,
/// with f_o = frequency_per_m · lacunarity^o,
///
/// i.e. fractal Perlin noise whose first octave has `frequency_per_m` cycles per metre and
/// whose octave amplitudes fall by the factor `roughness` (the fractal "roughness", also
/// called persistence or gain). Perlin noise lies in [−1, 1], so |h| ≤ amplitude_m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TerrainConfig {
    pub roughness: f64,
    pub frequency_per_m: f64,
    pub amplitude_m: f64,
    pub octaves: usize,
    pub lacunarity: f64,
    /// Side of the square heightfield (m), centred on the origin.
    pub size_m: f64,
    /// Grid spacing of the heightfield (m).
    pub cell_m: f64,
}

impl Default for TerrainConfig {
    fn default() -> Self {
        TerrainConfig {
            roughness: 0.3,
            frequency_per_m: 0.1,
            amplitude_m: 0.05,
            octaves: 4,
            lacunarity: 2.0,
            size_m: 60.0,
            cell_m: 0.25,
        }
    }
}

impl TerrainConfig {
    pub fn validate(&self, file: &str) -> Result<(), Error> {
        check_range(file, "sim.terrain.roughness", self.roughness, 0.0, 1.0)?;
        check_range(
            file,
            "sim.terrain.frequency_per_m",
            self.frequency_per_m,
            0.0,
            100.0,
        )?;
        check_range(file, "sim.terrain.amplitude_m", self.amplitude_m, 0.0, 1.0)?;
        check_range(file, "sim.terrain.octaves", self.octaves as f64, 1.0, 12.0)?;
        check_range(file, "sim.terrain.lacunarity", self.lacunarity, 1.0, 4.0)?;
        check_range(file, "sim.terrain.size_m", self.size_m, 1.0, 1000.0)?;
        check_range(file, "sim.terrain.cell_m", self.cell_m, 0.01, 1.0)?;
        let n = self.size_m / self.cell_m;
        check_range(
            file,
            "sim.terrain.size_m / sim.terrain.cell_m",
            n,
            2.0,
            4096.0,
        )
    }
}

/// The ground of one world.
#[derive(Clone, Debug, Default)]
pub enum Terrain {
    #[default]
    Flat,
    Hills(Arc<HeightGrid>),
}

impl Terrain {
    /// Builds the terrain of `kind`; hills are generated from `seed`.
    pub fn new(kind: TerrainKind, cfg: &TerrainConfig, seed: u64) -> Self {
        match kind {
            TerrainKind::Flat => Terrain::Flat,
            TerrainKind::Hills => Terrain::Hills(Arc::new(HeightGrid::hills(cfg, seed))),
        }
    }

    pub fn kind(&self) -> TerrainKind {
        match self {
            Terrain::Flat => TerrainKind::Flat,
            Terrain::Hills(_) => TerrainKind::Hills,
        }
    }

    /// Height of the ground surface (m) below the world point (x, y).
    pub fn height_at(&self, x_m: f32, y_m: f32) -> f32 {
        match self {
            Terrain::Flat => 0.0,
            Terrain::Hills(g) => g.height_at(x_m, y_m),
        }
    }

    /// The rapier collider of this ground.
    pub fn collider(&self) -> ColliderBuilder {
        match self {
            Terrain::Flat => {
                ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Z))
            }
            Terrain::Hills(g) => ColliderBuilder::new(g.shape.clone())
                // parry's heightfield is y-up; rotate +90° about x: local y → world z,
                // local z → world −y.
                .rotation(Vector::X * std::f32::consts::FRAC_PI_2),
        }
    }
}

/// A square height grid centred on the origin, and its parry heightfield.
#[derive(Debug)]
pub struct HeightGrid {
    /// Vertices per side.
    n: usize,
    cell_m: f32,
    half_size_m: f32,
    /// Heights (m) in parry's layout: index i + j·n, i along local z (= −world y),
    /// j along x.
    heights: Vec<f32>,
    shape: SharedShape,
}

impl HeightGrid {
    /// Fractal Perlin hills, see [`TerrainConfig`] for the formula.
    pub fn hills(cfg: &TerrainConfig, seed: u64) -> Self {
        let cells = (cfg.size_m / cfg.cell_m).round() as usize;
        let n = cells + 1;
        let cell_m = (cfg.size_m / cells as f64) as f32;
        let half = (cfg.size_m / 2.0) as f32;
        let noise = Perlin::new(seed);
        let norm: f64 = (0..cfg.octaves).map(|o| cfg.roughness.powi(o as i32)).sum();
        let mut heights = vec![0.0f32; n * n];
        for j in 0..n {
            for i in 0..n {
                let x = (-half + cell_m * j as f32) as f64;
                let y = -(-half + cell_m * i as f32) as f64;
                let mut h = 0.0;
                for o in 0..cfg.octaves {
                    let f = cfg.frequency_per_m * cfg.lacunarity.powi(o as i32);
                    h += cfg.roughness.powi(o as i32) * noise.at(f * x, f * y);
                }
                heights[i + j * n] = (cfg.amplitude_m * h / norm) as f32;
            }
        }
        let arr = Array2::new(n, n, heights.clone());
        let shape = SharedShape::heightfield(arr, Vector::new(2.0 * half, 1.0, 2.0 * half));
        HeightGrid {
            n,
            cell_m,
            half_size_m: half,
            heights,
            shape,
        }
    }

    /// The surface height below (x, y), interpolated on the same two triangles per cell
    /// that parry collides with (split along the p10–p01 diagonal). Outside the grid the
    /// nearest edge is used.
    pub fn height_at(&self, x_m: f32, y_m: f32) -> f32 {
        let cells = (self.n - 1) as f32;
        let u = ((x_m + self.half_size_m) / self.cell_m).clamp(0.0, cells);
        let v = ((-y_m + self.half_size_m) / self.cell_m).clamp(0.0, cells);
        let j = (u.floor() as usize).min(self.n - 2);
        let i = (v.floor() as usize).min(self.n - 2);
        let (fx, fz) = (u - j as f32, v - i as f32);
        let h = |i: usize, j: usize| self.heights[i + j * self.n];
        let (h00, h10, h01, h11) = (h(i, j), h(i + 1, j), h(i, j + 1), h(i + 1, j + 1));
        if fx + fz <= 1.0 {
            h00 + fz * (h10 - h00) + fx * (h01 - h00)
        } else {
            h11 + (1.0 - fz) * (h01 - h11) + (1.0 - fx) * (h10 - h11)
        }
    }

    /// The grid's vertices within `half_window_m` of (x, y) (world frame, m) and the
    /// triangles over them (vertex indices, counter-clockwise seen from above), each cell
    /// split along the p10–p01 diagonal as parry and [`HeightGrid::height_at`] split it:
    /// the ground as a viewer draws it.
    pub fn mesh_around(&self, x_m: f32, y_m: f32, half_window_m: f32) -> (Vec<[f32; 3]>, Vec<u32>) {
        let last = self.n - 1;
        let index = |v: f32| (v / self.cell_m).clamp(0.0, last as f32);
        let range = |centre: f32| {
            let lo = index(centre - half_window_m).floor() as usize;
            let hi = index(centre + half_window_m).ceil() as usize;
            (lo, hi.max(lo + 1).min(last))
        };
        let (j0, j1) = range(x_m + self.half_size_m);
        let (i0, i1) = range(self.half_size_m - y_m);
        let (i0, j0) = (i0.min(i1 - 1), j0.min(j1 - 1));
        let mut points = Vec::with_capacity((i1 - i0 + 1) * (j1 - j0 + 1));
        for i in i0..=i1 {
            for j in j0..=j1 {
                let x = -self.half_size_m + self.cell_m * j as f32;
                let y = self.half_size_m - self.cell_m * i as f32;
                points.push([x, y, self.heights[i + j * self.n]]);
            }
        }
        let w = j1 - j0 + 1;
        let at = |i: usize, j: usize| ((i - i0) * w + (j - j0)) as u32;
        let mut indices = Vec::with_capacity(6 * (i1 - i0) * (j1 - j0));
        for i in i0..i1 {
            for j in j0..j1 {
                let (p00, p10, p01, p11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
                indices.extend_from_slice(&[p00, p10, p01, p11, p01, p10]);
            }
        }
        (points, indices)
    }

    /// Largest |height| on the grid (m).
    pub fn max_abs_height_m(&self) -> f32 {
        self.heights.iter().fold(0.0, |m, h| m.max(h.abs()))
    }

    /// Half the side of the grid (m).
    pub fn half_size_m(&self) -> f32 {
        self.half_size_m
    }
}

/// Ken Perlin's improved gradient noise in 2D with the four diagonal gradients, so the
/// value lies in [−1, 1]; the permutation comes from the seed.
struct Perlin {
    perm: [u8; 512],
}

impl Perlin {
    fn new(seed: u64) -> Self {
        let mut p: Vec<u8> = (0..=255).collect();
        p.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
        let mut perm = [0u8; 512];
        for (k, v) in perm.iter_mut().enumerate() {
            *v = p[k & 255];
        }
        Perlin { perm }
    }

    fn at(&self, x: f64, y: f64) -> f64 {
        let (xf, yf) = (x.floor(), y.floor());
        let (xi, yi) = ((xf as i64 & 255) as usize, (yf as i64 & 255) as usize);
        let (dx, dy) = (x - xf, y - yf);
        let fade = |t: f64| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
        let (u, v) = (fade(dx), fade(dy));
        let p = &self.perm;
        let grad = |h: u8, x: f64, y: f64| {
            let gx = if h & 1 == 0 { x } else { -x };
            let gy = if h & 2 == 0 { y } else { -y };
            gx + gy
        };
        let aa = p[p[xi] as usize + yi];
        let ab = p[p[xi] as usize + yi + 1];
        let ba = p[p[xi + 1] as usize + yi];
        let bb = p[p[xi + 1] as usize + yi + 1];
        let lerp = |a: f64, b: f64, t: f64| a + t * (b - a);
        let x1 = lerp(grad(aa, dx, dy), grad(ba, dx - 1.0, dy), u);
        let x2 = lerp(grad(ab, dx, dy - 1.0), grad(bb, dx - 1.0, dy - 1.0), u);
        // With gradients (±1, ±1) 2D Perlin noise peaks at exactly ±1; clamp rounding.
        lerp(x1, x2, v).clamp(-1.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_viewer_mesh_is_the_surface_the_robot_collides_with() {
        let cfg = TerrainConfig::default();
        let g = HeightGrid::hills(&cfg, 7);
        let (points, indices) = g.mesh_around(1.3, -2.1, 1.0);
        // A 2 m window on a 0.25 m grid: 9 or 10 vertices a side, two triangles a cell.
        let side = (points.len() as f64).sqrt() as usize;
        assert_eq!(side * side, points.len());
        assert!((9..=10).contains(&side), "{side}");
        assert_eq!(indices.len(), 6 * (side - 1) * (side - 1));
        for p in &points {
            assert!((p[2] - g.height_at(p[0], p[1])).abs() < 1e-6, "{p:?}");
        }
        for t in indices.chunks(3) {
            let [a, b, c] = [0, 1, 2].map(|k| points[t[k] as usize]);
            // Counter-clockwise from above: the normal points up.
            let cross_z = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            assert!(cross_z > 0.0, "{t:?}");
            // The centroid lies on the collision surface (the same diagonal split).
            let m = [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0);
            assert!((m[2] - g.height_at(m[0], m[1])).abs() < 1e-5, "{m:?}");
        }
    }
}
