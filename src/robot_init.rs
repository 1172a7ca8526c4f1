//! `rhyloc robot init`: a robot profile written from a URDF alone. The URDF's structure
//! gives the legs and their order ([`crate::robot::urdf`]), its kinematics the base axes,
//! the reversed joints and a standing pose ([`crate::robot::detect`]); what a URDF cannot
//! say (PD gains, motor limits, rotor inertia) gets provisional values sized to the robot,
//! each marked in the file, and the gains are raised until a 10 s stand in the simulator
//! ([`crate::robot_check`]) holds and the scripted trot does not fall.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use serde::Serialize;

use crate::config::{SimConfig, TerrainKind};
use crate::error::Error;
use crate::report::{Report, decimal};
use crate::robot::axes::BaseAxes;
use crate::robot::kinematics::{Kinematics, standing_height_m};
use crate::robot::profile::{LimitSpec, RobotProfile};
use crate::robot::urdf::{self, Options};
use crate::robot::{
    self, JOINT_ROLES, JOINTS_PER_LEG, LEG_NAMES, NUM_JOINTS, NUM_LEGS, RobotModel, detect,
};
use crate::robot_check::{self, RobotCheck};
use crate::scenario::{self, Gait, Scenario};

/// Foot depth under the hip at the standing pose, as a fraction of the straight leg's
/// length: the A1's legged_gym pose (hip 0.8, knee −1.5 rad on 0.2 m + 0.2 m links) puts
/// the foot 0.292 m = 0.73 of 0.4 m under the hip.
pub const STAND_REACH_FRACTION: f64 = 0.73;
/// The knee's static sag under a quarter of the robot's weight that sets the provisional
/// kp (rad): kp = stance torque / sag.
pub const STAND_SAG_RAD: f64 = 0.05;
/// kp over kd of the provisional gains (1/s), the bundled robots' ratio (Mini Cheetah
/// 78 / 2, A1-class 40 / 1).
pub const KP_PER_KD_PER_S: f64 = 40.0;
/// Smallest provisional kp (N·m/rad).
pub const MIN_KP: f64 = 5.0;
/// Length of the scripted trot the gains must also carry without a fall (s).
pub const TROT_CHECK_S: f64 = 5.0;
/// Times the gains are doubled when the robot does not stand or falls in the trot.
pub const MAX_GAIN_DOUBLINGS: usize = 3;
/// Provisional peak torque over the knee's stance torque when the URDF gives no usable
/// `<limit effort>` (the bundled robots: A1-class 33.5 / 4.3 ≈ 7.8, Mini Cheetah
/// 18 / 3.3 ≈ 5.5).
pub const TORQUE_PER_STANCE_TORQUE: f64 = 6.0;
/// Provisional no-load speed when the URDF gives no usable `<limit velocity>` (rad/s;
/// Mini Cheetah 10.6, A1 21).
pub const PROVISIONAL_SPEED_RAD_S: f64 = 15.0;
/// Provisional reflected rotor inertia per joint (kg·m²; Mini Cheetah 0.0023–0.0055,
/// MuJoCo Menagerie's A1 0.01).
pub const PROVISIONAL_ARMATURE_KGM2: f64 = 0.005;
/// Half-width of the provisional range of a continuous joint around the pose (rad), per
/// role (ab/ad, hip, knee).
pub const CONTINUOUS_HALF_RANGE_RAD: [f64; JOINTS_PER_LEG] = [0.8, 1.5, 1.2];
/// The scripted trot's hip amplitude and knee lift (rad), signed by the robot's axes.
pub const TROT_HIP_AMPLITUDE_RAD: f64 = 0.15;
pub const TROT_KNEE_LIFT_RAD: f64 = 0.5;
/// Standard gravity (m/s²) for the stance torque.
const GRAVITY_M_S2: f64 = 9.81;

/// What `robot init` found and chose.
#[derive(Clone, Debug, Serialize)]
pub struct InitReport {
    pub urdf: String,
    pub profile: String,
    pub name: String,
    /// The base frame's forward and up axes in the URDF, and whether the legs' names gave
    /// the forward sign (else assumed).
    pub base_forward: &'static str,
    pub base_up: &'static str,
    pub forward_from_names: bool,
    /// The 12 leg joints in rhyloc's order (FR, FL, RR, RL × ab/ad, hip, knee).
    pub joints: Vec<String>,
    pub reversed_joints: Vec<String>,
    pub feet: Vec<String>,
    /// Continuous joints given a provisional range.
    pub continuous_joints: Vec<String>,
    pub inertia_from_collision: Vec<String>,
    pub inertia_balanced: Vec<String>,
    pub pose_rad: [f64; NUM_JOINTS],
    pub base_height_m: f64,
    pub kp: f64,
    pub kd: f64,
    pub gain_doublings: usize,
    /// The scripted trot on the written gains ([`TROT_CHECK_S`], `rhyloc sim --gait trot`):
    /// whether it fell, and its mean forward speed (m/s).
    pub trot_fell: bool,
    pub trot_speed_m_s: f32,
    /// "urdf" or "provisional".
    pub torque_limit_from: &'static str,
    pub speed_limit_from: &'static str,
    pub check: RobotCheck,
}

/// What goes into the profile file.
struct Draft {
    name: String,
    urdf: String,
    base: Option<BaseAxes>,
    reversed: Vec<String>,
    inertia_from_collision: bool,
    balance_inertia: bool,
    pose: [f64; NUM_JOINTS],
    base_height_m: f64,
    kp: f64,
    kd: f64,
    torque_limit_nm: Option<f64>,
    speed_limit_rad_s: Option<f64>,
    joints: BTreeMap<String, LimitSpec>,
    hip_sign: f64,
    knee_sign: f64,
    notes: Vec<String>,
    /// The foot links found, FR, FL, RR, RL.
    feet: [String; NUM_LEGS],
    /// Links whose collision meshes collide as convex hulls.
    hull_links: Vec<String>,
}

/// Links of a URDF with a mass but an all-zero inertia, and links whose inertia breaks
/// the triangle inequality.
fn inertia_problems(robot: &urdf_rs::Robot) -> (Vec<String>, Vec<String>) {
    let (mut zero, mut broken) = (Vec::new(), Vec::new());
    for link in &robot.links {
        let m = urdf::inertia_matrix(&link.inertial.inertia);
        if link.inertial.mass.value > 0.0 {
            if m == nalgebra::Matrix3::zeros() {
                zero.push(link.name.clone());
            } else if urdf::inertia_violation(&m, false).is_some_and(|w| w.contains("triangle")) {
                broken.push(link.name.clone());
            }
        }
    }
    (zero, broken)
}

/// `target` relative to folder `from`, both made absolute; `target` as given if they share
/// no root.
fn relative_path(target: &Path, from: &Path) -> String {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (t, f) = (abs(target), abs(from));
    let tc: Vec<Component> = t.components().collect();
    let fc: Vec<Component> = f.components().collect();
    let common = tc.iter().zip(&fc).take_while(|(a, b)| a == b).count();
    if common == 0 {
        return target.display().to_string();
    }
    let mut rel = PathBuf::new();
    for _ in common..fc.len() {
        rel.push("..");
    }
    for c in &tc[common..] {
        rel.push(c);
    }
    rel.display().to_string()
}

/// A profile name from the output file's stem: lower-case letters, digits, `_`, `-`.
fn profile_name(out: &Path) -> String {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().to_ascii_lowercase());
    let name: String = stem
        .unwrap_or_default()
        .chars()
        .map(|c| match c {
            'a'..='z' | '0'..='9' | '_' | '-' => c,
            _ => '_',
        })
        .collect();
    if name.is_empty() {
        "robot".into()
    } else {
        name
    }
}

/// The knee's torque holding a quarter of the robot's weight at pose `q` (N·m): the
/// weight share times the largest horizontal knee–foot distance.
fn stance_torque_nm(model: &RobotModel, q: &[f64; NUM_JOINTS]) -> f64 {
    let k = Kinematics::new(model);
    let lever = (0..NUM_LEGS)
        .map(|l| {
            let lq = [q[3 * l], q[3 * l + 1], q[3 * l + 2]];
            (k.joint_pos_body(l, 2, lq).x - k.foot_pos_body(l, lq).x).abs()
        })
        .fold(0.0, f64::max);
    model.total_mass_kg() * GRAVITY_M_S2 / NUM_LEGS as f64 * lever
}

fn round4(x: f64) -> f64 {
    crate::files::round_to(x, 4)
}

/// Writes a profile for the URDF at `urdf_path` to `out`, raising the gains until the robot
/// stands; `sim_config` builds the simulator's settings for a loaded model.
pub fn init(
    urdf_path: &Path,
    out: &Path,
    sim_config: &dyn Fn(&RobotModel) -> Result<SimConfig, Error>,
) -> Result<InitReport, Error> {
    let text = crate::files::read_text(urdf_path, "cannot read URDF")?;
    let file = urdf_path.display().to_string();
    let raw = urdf::read_raw(&text, &file)?;
    let (zero, broken) = inertia_problems(&raw);
    let mut opts = Options {
        dir: Some(urdf_path.parent().unwrap_or(Path::new(".")).to_path_buf()),
        inertia_from_collision: !zero.is_empty(),
        balance_inertia: !broken.is_empty(),
        survey: true,
        ..Options::default()
    };
    let guess = detect::base_axes(&urdf::parse_with(&text, &file, &opts)?)?;
    opts.base = (guess.axes != BaseAxes::STANDARD).then_some(guess.axes);
    let turned = urdf::parse_with(&text, &file, &opts)?;
    check_corners(&turned)?;
    opts.reversed_joints = detect::reversed_joints(&turned)?;
    let model = urdf::parse_with(&text, &file, &opts)?;
    let pose = detect::stance(&model, STAND_REACH_FRACTION)?.map(round4);
    let continuous: Vec<String> = (0..NUM_JOINTS)
        .map(|j| model.joint(j).name.clone())
        .filter(|n| {
            raw.joints
                .iter()
                .any(|j| &j.name == n && matches!(j.joint_type, urdf_rs::JointType::Continuous))
        })
        .collect();
    let mut joints = BTreeMap::new();
    for j in 0..NUM_JOINTS {
        let name = &model.joint(j).name;
        if continuous.contains(name) {
            let h = CONTINUOUS_HALF_RANGE_RAD[j % JOINTS_PER_LEG];
            joints.insert(
                name.clone(),
                LimitSpec {
                    lower_rad: round4(pose[j] - h),
                    upper_rad: round4(pose[j] + h),
                },
            );
        }
    }
    let torque_urdf = robot::urdf_per_role(&|j| model.joint(j).effort_nm).is_some();
    let speed_urdf = robot::urdf_per_role(&|j| model.joint(j).velocity_rad_s).is_some();
    let stance = stance_torque_nm(&model, &pose);
    let kp0 = (stance / STAND_SAG_RAD).max(MIN_KP).round();
    let (hip_sign, knee_sign) = detect::swing_signs(&model, &pose);
    let mut draft = Draft {
        name: profile_name(out),
        urdf: relative_path(urdf_path, out.parent().unwrap_or(Path::new("."))),
        base: opts.base,
        reversed: opts.reversed_joints.clone(),
        inertia_from_collision: opts.inertia_from_collision,
        balance_inertia: opts.balance_inertia,
        pose,
        base_height_m: 0.0,
        kp: kp0,
        kd: kp0 / KP_PER_KD_PER_S,
        torque_limit_nm: (!torque_urdf).then(|| round4(TORQUE_PER_STANCE_TORQUE * stance).max(1.0)),
        speed_limit_rad_s: (!speed_urdf).then_some(PROVISIONAL_SPEED_RAD_S),
        joints,
        hip_sign,
        knee_sign,
        notes: Vec::new(),
        feet: model.legs.clone().map(|l| l.foot.link),
        hull_links: hull_links(&model),
    };
    if !guess.forward_from_names {
        draft.notes.push(format!(
            "the legs' names do not say which end is the front: forward is assumed to be the \
             base's {}",
            guess.axes.forward.name()
        ));
    }
    let (loaded, check, trot, doublings) = settle(&mut draft, &model, out, urdf_path, sim_config)?;
    Ok(InitReport {
        urdf: urdf_path.display().to_string(),
        profile: out.display().to_string(),
        name: draft.name.clone(),
        base_forward: guess.axes.forward.name(),
        base_up: guess.axes.up.name(),
        forward_from_names: guess.forward_from_names,
        joints: (0..NUM_JOINTS)
            .map(|j| loaded.joint(j).name.clone())
            .collect(),
        reversed_joints: draft.reversed.clone(),
        feet: loaded.legs.iter().map(|l| l.foot.link.clone()).collect(),
        continuous_joints: continuous,
        inertia_from_collision: loaded.inertia_from_collision.clone(),
        inertia_balanced: loaded.inertia_balanced.iter().map(|b| b.line()).collect(),
        pose_rad: draft.pose,
        base_height_m: draft.base_height_m,
        kp: draft.kp,
        kd: draft.kd,
        gain_doublings: doublings,
        trot_fell: trot.fell,
        trot_speed_m_s: trot.forward_speed_mean_m_s,
        torque_limit_from: if torque_urdf { "urdf" } else { "provisional" },
        speed_limit_from: if speed_urdf { "urdf" } else { "provisional" },
        check,
    })
}

/// The links (trunk and leg bodies, merged links by their body) with a mesh collider.
fn hull_links(model: &RobotModel) -> Vec<String> {
    let bodies =
        std::iter::once(&model.trunk).chain(model.legs.iter().flat_map(|l| l.bodies.iter()));
    bodies
        .filter(|b| {
            b.colliders
                .iter()
                .any(|c| matches!(c.shape, robot::Shape::ConvexHull { .. }))
        })
        .map(|b| b.link.clone())
        .collect()
}

/// The four legs at their own corners of the turned trunk (front x > 0, right y < 0).
fn check_corners(model: &RobotModel) -> Result<(), Error> {
    for (l, leg) in model.legs.iter().enumerate() {
        let [x, y, _] = leg.joints[0].origin.xyz_m;
        let want = [(true, true), (true, false), (false, true), (false, false)][l];
        if (x > 0.0, y < 0.0) != want {
            return Err(Error::Urdf {
                file: model.source.clone(),
                msg: format!(
                    "with the base's forward and up axes detected, the legs are not one per \
                     corner (ab/ad joint '{}' at x = {x:.3}, y = {y:.3} m); give [base] \
                     forward and up in a profile by hand",
                    leg.joints[0].name
                ),
            });
        }
    }
    Ok(())
}

/// Writes the draft, stands the robot 10 s and trots it, and doubles the gains until it
/// stands and the trot does not fall (at most [`MAX_GAIN_DOUBLINGS`] times); the robot the
/// written profile loads, its last check and trot, and the doublings made.
fn settle(
    draft: &mut Draft,
    model: &RobotModel,
    out: &Path,
    urdf_path: &Path,
    sim_config: &dyn Fn(&RobotModel) -> Result<SimConfig, Error>,
) -> Result<(RobotModel, RobotCheck, scenario::Report, usize), Error> {
    let mut doublings = 0;
    loop {
        // The standing height the written pose gives on this URDF (the profile's check).
        draft.base_height_m = crate::files::round_to(standing_height_m(model, &draft.pose), 3);
        let text = profile_toml(draft);
        RobotProfile::parse(&text, &out.display().to_string())?;
        crate::files::write_atomic(out, text.as_bytes())?;
        let loaded = robot::load(Some(out), None).map_err(|e| {
            Error::invalid(
                "robot init",
                format!(
                    "the profile written for {} does not load: {e}",
                    urdf_path.display()
                ),
            )
        })?;
        let cfg = sim_config(&loaded)?;
        let check = robot_check::check(&loaded, &cfg)?;
        let trot = scenario::run(
            &loaded,
            &cfg,
            &Scenario {
                terrain: TerrainKind::Flat,
                gait: Gait::Trot,
                seconds: TROT_CHECK_S,
                push_newtons: 0.0,
                drop_height_m: 0.0,
                seed: 0,
            },
        )?;
        if (check.stands && !trot.fell) || doublings == MAX_GAIN_DOUBLINGS {
            return Ok((loaded, check, trot, doublings));
        }
        doublings += 1;
        draft.kp *= 2.0;
        draft.kd *= 2.0;
    }
}

fn leg_toml(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// The profile as TOML with a comment on every detected and provisional value.
fn profile_toml(d: &Draft) -> String {
    let mut t = vec![
        format!("# Written by `rhyloc robot init` from {}.", d.urdf),
        "# PROVISIONAL marks a value the URDF does not give: check it against the robot."
            .to_string(),
        "# `rhyloc robot check` on this file reports the model and stands the robot 10 s;"
            .to_string(),
        "# docs/robots.md describes every key.".to_string(),
    ];
    t.extend(d.notes.iter().map(|n| format!("# Note: {n}.")));
    t.push(format!("name = \"{}\"", d.name));
    t.push(format!("urdf = {:?}", d.urdf));
    t.push("# FK height of the trunk origin over flat ground at the pose below.".into());
    t.push(format!("base_height_m = {:?}", d.base_height_m));
    if d.inertia_from_collision {
        t.push(
            "# Some links have a mass but a zero inertia: take it from their collision shapes."
                .into(),
        );
        t.push("inertia_from_collision = true".into());
    }
    if d.balance_inertia {
        t.push(
            "# Some link inertias break the triangle inequality: use the nearest valid ones."
                .into(),
        );
        t.push("balance_inertia = true".into());
    }
    if !d.reversed.is_empty() {
        t.push(
            "# Detected: these joints' axes point against the same role's on the other legs;"
                .into(),
        );
        t.push("# rhyloc negates their angles (a hardware driver negates them back).".into());
        t.push(format!("reversed_joints = {:?}", d.reversed));
    }
    t.push(String::new());
    t.push("[pose]".into());
    t.push(format!(
        "# Detected: each foot under its hip, {STAND_REACH_FRACTION} of the straight leg below it."
    ));
    t.push(format!(
        "leg_rad = {}   # FR; the other legs below",
        leg_toml(&d.pose[0..3])
    ));
    for (l, leg) in LEG_NAMES.iter().enumerate().skip(1) {
        t.push(format!("{} = {}", leg, leg_toml(&d.pose[3 * l..3 * l + 3])));
    }
    t.push(String::new());
    t.push("[actuator]".into());
    t.push(format!(
        "kp = {:?}   # PROVISIONAL: {STAND_SAG_RAD} rad of knee sag under a quarter of the weight",
        d.kp
    ));
    t.push(format!(
        "kd = {:?}   # PROVISIONAL: kp / {KP_PER_KD_PER_S}",
        round4(d.kd)
    ));
    match d.torque_limit_nm {
        Some(v) => t.push(format!(
            "torque_limit_nm = {v:?}   # PROVISIONAL: the URDF's <limit effort> is not one positive value"
        )),
        None => t.push("# torque_limit_nm: the URDF's <limit effort> (check it against the motors)".into()),
    }
    match d.speed_limit_rad_s {
        Some(v) => t.push(format!(
            "speed_limit_rad_s = {v:?}   # PROVISIONAL: the URDF's <limit velocity> is not one positive value"
        )),
        None => t.push("# speed_limit_rad_s: the URDF's <limit velocity> (check it against the motors)".into()),
    }
    t.push(format!(
        "armature_kgm2 = {}   # PROVISIONAL: the reflected rotor inertia per role",
        leg_toml(&[PROVISIONAL_ARMATURE_KGM2; JOINTS_PER_LEG])
    ));
    t.push("safe_mode_kd = 1.0   # PROVISIONAL: deploy's safe mode, damping only".into());
    if let Some(b) = d.base {
        t.push(String::new());
        t.push("[base]".into());
        t.push("# Detected: the URDF base frame's axes that point forward and up.".into());
        t.push(format!("forward = \"{}\"", b.forward.name()));
        t.push(format!("up = \"{}\"", b.up.name()));
    }
    for (name, l) in &d.joints {
        t.push(String::new());
        t.push(format!("[joints.{name}]"));
        t.push("# PROVISIONAL: the URDF's joint is continuous; a range around the pose.".into());
        t.push(format!("lower_rad = {:?}", l.lower_rad));
        t.push(format!("upper_rad = {:?}", l.upper_rad));
    }
    t.push(String::new());
    t.push("[feet]".into());
    t.push("# Detected: the sphere farthest down each shank.".into());
    t.push(format!("links = {:?}", d.feet));
    if !d.hull_links.is_empty() {
        t.push(String::new());
        t.push("[collision]".into());
        t.push(format!(
            "# These links' meshes collide as their convex hulls: {}.",
            d.hull_links.join(", ")
        ));
        t.push("# Name a concave one here to split it into convex parts.".into());
        t.push("decompose = []".into());
    }
    t.push(String::new());
    t.push("[gait]".into());
    t.push(
        "# `rhyloc sim --gait trot`, signed by the joints' axes: the hip swings the foot".into(),
    );
    t.push("# forward, the knee bends to lift it.".into());
    t.push(format!(
        "trot_hip_amplitude_rad = {:?}",
        TROT_HIP_AMPLITUDE_RAD * d.hip_sign
    ));
    t.push(format!(
        "trot_knee_lift_rad = {:?}",
        TROT_KNEE_LIFT_RAD * d.knee_sign
    ));
    t.push(String::new());
    t.join("\n")
}

impl Report for InitReport {
    fn text(&self) -> String {
        let d = |v: f64| decimal(v, 4);
        let mut out = vec![format!(
            "wrote {} (profile '{}') for {}",
            self.profile, self.name, self.urdf
        )];
        out.push(format!(
            "base: forward {}{}, up {}",
            self.base_forward,
            if self.forward_from_names {
                " (by the legs' names)"
            } else {
                " (assumed)"
            },
            self.base_up
        ));
        for (l, leg) in LEG_NAMES.iter().enumerate() {
            let j = &self.joints[3 * l..3 * l + 3];
            let q = &self.pose_rad[3 * l..3 * l + 3];
            let roles: Vec<String> = (0..JOINTS_PER_LEG)
                .map(|k| format!("{} {} {}", JOINT_ROLES[k], j[k], d(q[k])))
                .collect();
            out.push(format!(
                "{}: {}; foot {}",
                leg,
                roles.join(", "),
                self.feet[l]
            ));
        }
        let list = |v: &[String]| {
            if v.is_empty() {
                "none".to_string()
            } else {
                v.join(", ")
            }
        };
        out.push(format!("reversed joints: {}", list(&self.reversed_joints)));
        out.push(format!(
            "continuous joints given a provisional range: {}",
            list(&self.continuous_joints)
        ));
        out.push(format!(
            "inertia from collision shapes: {}",
            list(&self.inertia_from_collision)
        ));
        out.extend(
            self.inertia_balanced
                .iter()
                .map(|b| format!("balanced {b}")),
        );
        out.push(format!(
            "provisional gains kp {} kd {} (doubled {} times); torque limit: {}, speed limit: {}",
            d(self.kp),
            d(self.kd),
            self.gain_doublings,
            self.torque_limit_from,
            self.speed_limit_from
        ));
        out.push(format!(
            "scripted trot {TROT_CHECK_S} s on these gains: {}, {} m/s",
            if self.trot_fell { "fell" } else { "no fall" },
            d(self.trot_speed_m_s as f64)
        ));
        out.push(self.check.text());
        out.join("\n")
    }
}
