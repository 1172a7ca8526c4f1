//! Configuration values with their SPEC.md defaults and allowed ranges.
//!
//! Every struct refuses unknown keys (`deny_unknown_fields`) and has a `validate` that
//! names the key, the allowed range and the file in its message.

use serde::{Deserialize, Serialize};

use crate::error::Error;

/// Physics and actuators (SPEC.md §2–3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Physics time step (s). SPEC: 2000 Hz.
    pub dt_s: f64,
    /// PD stiffness (N·m/rad).
    pub kp: f64,
    /// PD damping (N·m·s/rad).
    pub kd: f64,
    /// Motor torque limit (N·m).
    pub torque_limit_nm: f64,
    /// Joint speed at which the motor's torque in the direction of motion reaches zero (rad/s).
    pub speed_limit_rad_s: f64,
    /// rapier solver iterations per physics step. 1 is measured to stand, trot and take
    /// pushes at 2 kHz and costs ~2.5× less than rapier's default of 4 (see README).
    pub solver_iterations: usize,
    /// Ground-contact stiffness as rapier's spring natural frequency (Hz). rapier's
    /// contact spring is k = m_eff·(2πf)² with m_eff the colliding body's own mass, and a
    /// foot sits on a 0.064 kg shank: its default 60 Hz lets the feet sink ~1 cm under the
    /// robot's weight and the robot rock on them. See README, "Simulator".
    pub contact_frequency_hz: f64,
    /// Ground-contact damping ratio.
    pub contact_damping_ratio: f64,
    /// Reflected rotor inertia per joint role (ab/ad, hip, knee) in kg·m², added to the
    /// moved body about the joint axis: Cheetah-Software's rotor (63e-6 kg·m² about its
    /// spin axis) times the gear ratio squared (6, 6, 9.33). Real actuators have it, and
    /// without it the 0.064 kg shank is so light that explicit PD damping (Kd·dt/I ≈ 1.3)
    /// makes an unloaded knee chatter at the step rate.
    pub armature_kgm2: [f64; 3],
    /// Enforce the URDF joint limits in rapier (targets are clamped to them either way).
    pub joint_limits: bool,
    /// Also collide thighs and shanks with the ground (off: only trunk and feet collide).
    pub leg_ground_collision: bool,
    /// Ground friction coefficient (feet and trunk against the terrain).
    pub friction: f64,
    pub terrain: TerrainConfig,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            dt_s: 0.0005,
            kp: 78.0,
            kd: 2.0,
            torque_limit_nm: 18.0,
            speed_limit_rad_s: 10.6,
            solver_iterations: 1,
            contact_frequency_hz: 150.0,
            contact_damping_ratio: 1.0,
            armature_kgm2: [0.002268, 0.002268, 0.005484],
            joint_limits: true,
            leg_ground_collision: false,
            friction: 1.0,
            terrain: TerrainConfig::default(),
        }
    }
}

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
        match s {
            "flat" => Ok(TerrainKind::Flat),
            "hills" => Ok(TerrainKind::Hills),
            _ => Err(format!("unknown terrain '{s}' (allowed: flat, hills)")),
        }
    }
}

/// The hills heightfield (SPEC.md §3). Height at (x, y) in metres:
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
            octaves: 6,
            lacunarity: 2.0,
            size_m: 40.0,
            cell_m: 0.1,
        }
    }
}

/// Checks `lo <= v <= hi` (and finiteness) for key `key` of `file`.
pub fn check_range(file: &str, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), Error> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(Error::Config {
            file: file.into(),
            msg: format!("{key} = {v} is out of range; allowed {lo} ..= {hi}"),
        })
    }
}

impl SimConfig {
    /// Range checks; `file` names the source in messages.
    pub fn validate(&self, file: &str) -> Result<(), Error> {
        check_range(file, "sim.dt_s", self.dt_s, 1e-5, 0.01)?;
        check_range(file, "sim.kp", self.kp, 0.0, 1000.0)?;
        check_range(file, "sim.kd", self.kd, 0.0, 100.0)?;
        check_range(
            file,
            "sim.torque_limit_nm",
            self.torque_limit_nm,
            0.0,
            1000.0,
        )?;
        check_range(
            file,
            "sim.speed_limit_rad_s",
            self.speed_limit_rad_s,
            0.1,
            1000.0,
        )?;
        check_range(
            file,
            "sim.solver_iterations",
            self.solver_iterations as f64,
            1.0,
            64.0,
        )?;
        check_range(
            file,
            "sim.contact_frequency_hz",
            self.contact_frequency_hz,
            1.0,
            2000.0,
        )?;
        check_range(
            file,
            "sim.contact_damping_ratio",
            self.contact_damping_ratio,
            0.0,
            100.0,
        )?;
        for (k, a) in self.armature_kgm2.iter().enumerate() {
            check_range(file, &format!("sim.armature_kgm2[{k}]"), *a, 0.0, 1.0)?;
        }
        check_range(file, "sim.friction", self.friction, 0.0, 5.0)?;
        self.terrain.validate(file)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_match_the_spec() {
        let c = SimConfig::default();
        c.validate("default").unwrap();
        assert_eq!(
            (c.dt_s, c.kp, c.kd, c.torque_limit_nm),
            (0.0005, 78.0, 2.0, 18.0)
        );
        assert_eq!(c.speed_limit_rad_s, 10.6);
        let t = &c.terrain;
        assert_eq!(
            (t.roughness, t.frequency_per_m, t.amplitude_m),
            (0.3, 0.1, 0.05)
        );
    }

    #[test]
    fn unknown_keys_are_refused_by_name() {
        let e = toml::from_str::<SimConfig>("kp = 78.0\nkpp = 1.0\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `kpp`"), "{e}");
        let e = toml::from_str::<SimConfig>("[terrain]\nroughnes = 0.3\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `roughnes`"), "{e}");
    }

    #[test]
    fn out_of_range_values_name_key_range_and_file() {
        let c: SimConfig = toml::from_str("dt_s = 0.5\n").unwrap();
        let e = c.validate("configs/x.toml").unwrap_err().to_string();
        assert_eq!(
            e,
            "configs/x.toml: sim.dt_s = 0.5 is out of range; allowed 0.00001 ..= 0.01"
        );
        let c: SimConfig = toml::from_str("[terrain]\ncell_m = 0.0001\n").unwrap();
        let e = c.validate("f.toml").unwrap_err().to_string();
        assert!(e.contains("sim.terrain.cell_m = 0.0001"), "{e}");
        let nan = SimConfig {
            kp: f64::NAN,
            ..SimConfig::default()
        };
        assert!(
            nan.validate("f")
                .unwrap_err()
                .to_string()
                .contains("sim.kp = NaN")
        );
    }
}
