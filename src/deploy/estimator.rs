//! Base state estimation as in MIT Cheetah-Software's LinearKFPositionVelocityEstimator: a
//! linear Kalman filter over base position, base velocity and the four foot positions
//! (world frame, 18 states), driven by the IMU's acceleration, corrected by leg kinematics.
//! Stance feet are trusted (their kinematic foot velocity says the base velocity, their
//! height is the ground's), swing feet are not, with a trust ramp at both ends of stance.
//! Which feet stand comes from the RG phases (paper Sec. IV-C); without them (`None`) every
//! foot is a swing foot and the estimate rests on the IMU alone (the paper's Fig. 6 ablation).

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};

use crate::robot::{JOINTS_PER_LEG, NUM_JOINTS, NUM_LEGS, kinematics::Kinematics};

/// The state x, world frame: base position (m), base velocity (m/s), then each foot's
/// position (m), three entries from these offsets.
const X_BASE_POS: usize = 0;
const X_BASE_VEL: usize = 3;
const X_FOOT_POS: usize = 6;
const NX: usize = X_FOOT_POS + 3 * NUM_LEGS;
/// The measurement y: per foot the base position relative to the foot (m), the base
/// velocity that foot implies (m/s), the foot's height (m), in blocks from these offsets.
const Y_BASE_REL_FOOT: usize = 0;
const Y_BASE_VEL: usize = 3 * NUM_LEGS;
const Y_FOOT_Z: usize = 6 * NUM_LEGS;
const NY: usize = Y_FOOT_Z + NUM_LEGS;
/// Initial state covariance, P₀ = this · I (Cheetah-Software's).
const INITIAL_COVARIANCE: f64 = 100.0;
/// Cheetah-Software scales the base position and velocity process noise by dt / 20 and
/// dt · 9.8 / 20 (its 9.8 is g in m/s²).
const PROCESS_NOISE_DIVISOR: f64 = 20.0;
const PROCESS_NOISE_G_M_S2: f64 = 9.8;
type MatX = SMatrix<f64, NX, NX>;
type MatY = SMatrix<f64, NY, NY>;
type MatYX = SMatrix<f64, NY, NX>;

/// Noise parameters (Cheetah-Software's defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct EstimatorConfig {
    pub process_noise_pimu: f64,
    pub process_noise_vimu: f64,
    pub process_noise_pfoot: f64,
    pub sensor_noise_pimu_rel_foot: f64,
    pub sensor_noise_vimu_rel_foot: f64,
    pub sensor_noise_zfoot: f64,
    /// A distrusted foot's noise is (1 + (1 − trust) · this) times a trusted one's.
    pub high_suspect_number: f64,
    /// Share of the stance phase over which trust ramps up (and down at its end).
    pub trust_window: f64,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig {
            process_noise_pimu: 0.02,
            process_noise_vimu: 0.02,
            process_noise_pfoot: 0.002,
            sensor_noise_pimu_rel_foot: 0.001,
            sensor_noise_vimu_rel_foot: 0.1,
            sensor_noise_zfoot: 0.001,
            high_suspect_number: 100.0,
            trust_window: 0.2,
        }
    }
}

/// One estimator step's inputs.
pub struct EstimatorInput<'a> {
    pub dt_s: f64,
    /// Body → world.
    pub orientation: UnitQuaternion<f64>,
    pub gyro_body: Vector3<f64>,
    /// IMU specific force (body frame).
    pub accel_body: Vector3<f64>,
    pub q: &'a [f64; NUM_JOINTS],
    pub qd: &'a [f64; NUM_JOINTS],
    /// Stance progress in [0, 1) per leg for legs in stance, `None` for swing; `None`
    /// altogether: no contact information.
    pub contact_phase: Option<[Option<f64>; NUM_LEGS]>,
}

#[derive(Clone, Debug)]
pub struct Estimator {
    cfg: EstimatorConfig,
    kin: Kinematics,
    x: SVector<f64, NX>,
    p: MatX,
    /// Measurement matrix (constant): p − p_foot, v, foot height.
    c: MatYX,
    gravity_world: Vector3<f64>,
}

/// y = C x: per foot p − p_foot, the base velocity, the foot's z (the `Y_…` blocks).
fn measurement_matrix() -> MatYX {
    let i3 = nalgebra::Matrix3::<f64>::identity();
    let mut c = MatYX::zeros();
    for l in 0..NUM_LEGS {
        let foot = X_FOOT_POS + 3 * l;
        c.fixed_view_mut::<3, 3>(Y_BASE_REL_FOOT + 3 * l, X_BASE_POS)
            .copy_from(&i3);
        c.fixed_view_mut::<3, 3>(Y_BASE_REL_FOOT + 3 * l, foot)
            .copy_from(&(-i3));
        c.fixed_view_mut::<3, 3>(Y_BASE_VEL + 3 * l, X_BASE_VEL)
            .copy_from(&i3);
        c[(Y_FOOT_Z + l, foot + 2)] = 1.0;
    }
    c
}

impl Estimator {
    /// Starts at rest with the base at height `base_height_m` above the origin and the feet
    /// where the kinematics put them for `q` with orientation `orientation`.
    pub fn new(
        cfg: EstimatorConfig,
        kin: Kinematics,
        base_height_m: f64,
        orientation: UnitQuaternion<f64>,
        q: &[f64; NUM_JOINTS],
    ) -> Self {
        let mut x = SVector::<f64, NX>::zeros();
        x[X_BASE_POS + 2] = base_height_m;
        for l in 0..NUM_LEGS {
            let f = orientation * kin.foot_pos_body(l, leg(q, l))
                + Vector3::new(0.0, 0.0, base_height_m);
            x.fixed_rows_mut::<3>(X_FOOT_POS + 3 * l).copy_from(&f);
        }
        Estimator {
            cfg,
            kin,
            x,
            p: MatX::identity() * INITIAL_COVARIANCE,
            c: measurement_matrix(),
            gravity_world: Vector3::new(0.0, 0.0, -crate::sim::GRAVITY_M_S2),
        }
    }

    pub fn position_world(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(X_BASE_POS).into_owned()
    }

    pub fn velocity_world(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(X_BASE_VEL).into_owned()
    }

    /// Stance trust from stance progress s ∈ [0, 1): ramps over the first and last
    /// `trust_window` of stance (Cheetah-Software).
    pub fn trust(&self, s: f64) -> f64 {
        let w = self.cfg.trust_window;
        if s < w {
            s / w
        } else if s > 1.0 - w {
            (1.0 - s) / w
        } else {
            1.0
        }
    }

    /// Predict with the IMU, correct with the legs.
    pub fn step(&mut self, u: &EstimatorInput) {
        let c = &self.cfg;
        let dt = u.dt_s;
        let r = u.orientation;
        let a_world = r * u.accel_body + self.gravity_world;
        let mut a = MatX::identity();
        a.fixed_view_mut::<3, 3>(X_BASE_POS, X_BASE_VEL)
            .copy_from(&(nalgebra::Matrix3::identity() * dt));
        let mut b = SMatrix::<f64, NX, 3>::zeros();
        b.fixed_view_mut::<3, 3>(X_BASE_VEL, 0)
            .copy_from(&(nalgebra::Matrix3::identity() * dt));
        let mut q = MatX::zeros();
        let i3 = nalgebra::Matrix3::<f64>::identity();
        q.fixed_view_mut::<3, 3>(X_BASE_POS, X_BASE_POS)
            .copy_from(&(i3 * (dt / PROCESS_NOISE_DIVISOR * c.process_noise_pimu)));
        let g = PROCESS_NOISE_G_M_S2;
        q.fixed_view_mut::<3, 3>(X_BASE_VEL, X_BASE_VEL)
            .copy_from(&(i3 * (dt * g / PROCESS_NOISE_DIVISOR * c.process_noise_vimu)));
        let mut rn = MatY::identity();
        for i in 0..3 * NUM_LEGS {
            rn[(Y_BASE_REL_FOOT + i, Y_BASE_REL_FOOT + i)] = c.sensor_noise_pimu_rel_foot;
            rn[(Y_BASE_VEL + i, Y_BASE_VEL + i)] = c.sensor_noise_vimu_rel_foot;
        }
        for i in 0..NUM_LEGS {
            rn[(Y_FOOT_Z + i, Y_FOOT_Z + i)] = c.sensor_noise_zfoot;
        }
        let cm = self.c;
        // Predict.
        let x_pred = a * self.x + b * a_world;
        let v_pred = x_pred.fixed_rows::<3>(X_BASE_VEL).into_owned();
        let p_pred_base = x_pred.fixed_rows::<3>(X_BASE_POS).into_owned();
        let mut y = SVector::<f64, NY>::zeros();
        for l in 0..NUM_LEGS {
            let trust = match u.contact_phase {
                Some(ph) => ph[l].map_or(0.0, |s| self.trust(s)),
                None => 0.0,
            };
            let suspect = 1.0 + (1.0 - trust) * c.high_suspect_number;
            for k in 0..3 {
                let f = X_FOOT_POS + 3 * l + k;
                q[(f, f)] = dt * c.process_noise_pfoot * suspect;
                let (yp, yv) = (Y_BASE_REL_FOOT + 3 * l + k, Y_BASE_VEL + 3 * l + k);
                rn[(yp, yp)] *= suspect;
                rn[(yv, yv)] *= suspect;
            }
            rn[(Y_FOOT_Z + l, Y_FOOT_Z + l)] *= suspect;
            let ql = leg(u.q, l);
            let qdl = leg(u.qd, l);
            let p_rel_body = self.kin.foot_pos_body(l, ql);
            let dp_rel_body = self.kin.foot_vel_body(l, ql, qdl);
            let p_rel = r * p_rel_body;
            // A standing foot does not move: the base moves at −(ω × p + J q̇), in the world.
            let dp_rel = r * (u.gyro_body.cross(&p_rel_body) + dp_rel_body);
            y.fixed_rows_mut::<3>(Y_BASE_REL_FOOT + 3 * l)
                .copy_from(&(-p_rel));
            y.fixed_rows_mut::<3>(Y_BASE_VEL + 3 * l)
                .copy_from(&(v_pred * (1.0 - trust) + (-dp_rel) * trust));
            let foot_z = p_pred_base[2] + p_rel[2];
            y[Y_FOOT_Z + l] = (1.0 - trust) * foot_z;
        }
        let p_pred = a * self.p * a.transpose() + q;
        let s = cm * p_pred * cm.transpose() + rn;
        let innovation = y - cm * x_pred;
        let Some(chol) = s.cholesky() else {
            // Not positive definite (cannot happen with these noises): keep the prediction.
            self.x = x_pred;
            self.p = p_pred;
            return;
        };
        let k_t = chol.solve(&(cm * p_pred)); // (S⁻¹ C P)ᵀ = P Cᵀ S⁻¹ = K
        self.x = x_pred + k_t.transpose() * innovation;
        let ikc = MatX::identity() - k_t.transpose() * cm;
        self.p = ikc * p_pred;
        self.p = (self.p + self.p.transpose()) * 0.5;
    }
}

/// Leg `l`'s three entries of a 12-vector in joint order.
pub fn leg(v: &[f64; NUM_JOINTS], l: usize) -> [f64; JOINTS_PER_LEG] {
    [v[3 * l], v[3 * l + 1], v[3 * l + 2]]
}
