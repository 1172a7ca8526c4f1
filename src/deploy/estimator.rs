//! Base state estimation as in MIT Cheetah-Software's LinearKFPositionVelocityEstimator: a
//! linear Kalman filter over base position, base velocity and the four foot positions
//! (world frame, 18 states), driven by the IMU's acceleration, corrected by leg kinematics.
//! Stance feet are trusted (their kinematic foot velocity says the base velocity, their
//! height is the ground's), swing feet are not, with a trust ramp at both ends of stance.
//! Which feet stand comes from the RG phases (paper Sec. IV-C); without them (`None`) every
//! foot is a swing foot and the estimate rests on the IMU alone (the paper's Fig. 6 ablation).

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};

use crate::robot::{JOINTS_PER_LEG, NUM_LEGS, kinematics::Kinematics};

const NX: usize = 18;
const NY: usize = 28;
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
    pub q: &'a [f64; 12],
    pub qd: &'a [f64; 12],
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

/// y = C x: per foot p − p_foot (rows 0–11), the base velocity (12–23), the foot's z (24–27).
fn measurement_matrix() -> MatYX {
    let i3 = nalgebra::Matrix3::<f64>::identity();
    let mut c = MatYX::zeros();
    for l in 0..NUM_LEGS {
        c.fixed_view_mut::<3, 3>(3 * l, 0).copy_from(&i3);
        c.fixed_view_mut::<3, 3>(3 * l, 6 + 3 * l).copy_from(&(-i3));
        c.fixed_view_mut::<3, 3>(12 + 3 * l, 3).copy_from(&i3);
        c[(24 + l, 6 + 3 * l + 2)] = 1.0;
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
        q: &[f64; 12],
    ) -> Self {
        let mut x = SVector::<f64, NX>::zeros();
        x[2] = base_height_m;
        for l in 0..NUM_LEGS {
            let f = orientation * kin.foot_pos_body(l, leg(q, l))
                + Vector3::new(0.0, 0.0, base_height_m);
            x.fixed_rows_mut::<3>(6 + 3 * l).copy_from(&f);
        }
        Estimator {
            cfg,
            kin,
            x,
            p: MatX::identity() * 100.0,
            c: measurement_matrix(),
            gravity_world: Vector3::new(0.0, 0.0, -crate::sim::GRAVITY_M_S2),
        }
    }

    pub fn position_world(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(0).into_owned()
    }

    pub fn velocity_world(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(3).into_owned()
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
        a.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(nalgebra::Matrix3::identity() * dt));
        let mut b = SMatrix::<f64, NX, 3>::zeros();
        b.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(nalgebra::Matrix3::identity() * dt));
        let mut q = MatX::zeros();
        let i3 = nalgebra::Matrix3::<f64>::identity();
        q.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(i3 * (dt / 20.0 * c.process_noise_pimu)));
        q.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(i3 * (dt * 9.8 / 20.0 * c.process_noise_vimu)));
        let mut rn = MatY::identity();
        for i in 0..12 {
            rn[(i, i)] = c.sensor_noise_pimu_rel_foot;
            rn[(12 + i, 12 + i)] = c.sensor_noise_vimu_rel_foot;
        }
        for i in 0..NUM_LEGS {
            rn[(24 + i, 24 + i)] = c.sensor_noise_zfoot;
        }
        let cm = self.c;
        // Predict.
        let x_pred = a * self.x + b * a_world;
        let v_pred = x_pred.fixed_rows::<3>(3).into_owned();
        let p_pred_base = x_pred.fixed_rows::<3>(0).into_owned();
        let mut y = SVector::<f64, NY>::zeros();
        for l in 0..NUM_LEGS {
            let trust = match u.contact_phase {
                Some(ph) => ph[l].map_or(0.0, |s| self.trust(s)),
                None => 0.0,
            };
            let suspect = 1.0 + (1.0 - trust) * c.high_suspect_number;
            for k in 0..3 {
                let f = 6 + 3 * l + k;
                q[(f, f)] = dt * c.process_noise_pfoot * suspect;
                rn[(3 * l + k, 3 * l + k)] *= suspect;
                rn[(12 + 3 * l + k, 12 + 3 * l + k)] *= suspect;
            }
            rn[(24 + l, 24 + l)] *= suspect;
            let ql = leg(u.q, l);
            let qdl = leg(u.qd, l);
            let p_rel_body = self.kin.foot_pos_body(l, ql);
            let dp_rel_body = self.kin.foot_vel_body(l, ql, qdl);
            let p_rel = r * p_rel_body;
            // A standing foot does not move: the base moves at −(ω × p + J q̇), in the world.
            let dp_rel = r * (u.gyro_body.cross(&p_rel_body) + dp_rel_body);
            y.fixed_rows_mut::<3>(3 * l).copy_from(&(-p_rel));
            y.fixed_rows_mut::<3>(12 + 3 * l)
                .copy_from(&(v_pred * (1.0 - trust) + (-dp_rel) * trust));
            let foot_z = p_pred_base[2] + p_rel[2];
            y[24 + l] = (1.0 - trust) * foot_z;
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
pub fn leg(v: &[f64; 12], l: usize) -> [f64; JOINTS_PER_LEG] {
    [v[3 * l], v[3 * l + 1], v[3 * l + 2]]
}
