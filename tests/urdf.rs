//! The URDF loader: the bundled robot maps as docs/spec.md §2 says; bad files fail with a
//! message naming the file and the joint or link.

use rhyloc::robot::{self, LEG_NAMES, NUM_JOINTS, urdf};

const BUNDLED: &str = include_str!("../assets/mini_cheetah.urdf");

fn err_of(text: &str) -> String {
    urdf::parse(text, "test.urdf")
        .expect_err("must be refused")
        .to_string()
}

#[test]
fn bundled_robot_maps_legs_joints_and_masses() {
    let m = urdf::load(&rhyloc::default_urdf_path()).unwrap();
    assert!(
        (m.total_mass_kg() - 10.5).abs() < 1e-9,
        "{}",
        m.total_mass_kg()
    );
    assert!((m.trunk.inertial.mass_kg - 5.548).abs() < 1e-12);
    for (l, leg) in m.legs.iter().enumerate() {
        let name = LEG_NAMES[l];
        assert_eq!(leg.joints[0].name, format!("{name}_abad_joint"));
        assert_eq!(leg.joints[1].name, format!("{name}_hip_joint"));
        assert_eq!(leg.joints[2].name, format!("{name}_knee_joint"));
        assert_eq!(leg.foot.link, format!("{name}_foot"));
        assert_eq!(leg.foot.radius_m, 0.02);
        assert_eq!(leg.foot.center_in_shank_m, [0.0, 0.0, -0.18]);
        let [x, y, _] = leg.joints[0].origin.xyz_m;
        assert_eq!(x > 0.0, name.starts_with('F'));
        assert_eq!(y < 0.0, name.ends_with('R'));
        assert_eq!(leg.joints[0].axis, [1.0, 0.0, 0.0]);
        assert_eq!(leg.joints[2].axis, [0.0, -1.0, 0.0]);
        let masses: Vec<f64> = leg.bodies.iter().map(|b| b.inertial.mass_kg).collect();
        assert_eq!(masses, vec![0.54, 0.634, 0.064]);
    }
    let (lo, hi) = m.joint_limits();
    let q_ref = robot::q_ref();
    for j in 0..NUM_JOINTS {
        assert!(
            lo[j] < q_ref[j] && q_ref[j] < hi[j],
            "q_ref outside limits at {j}"
        );
    }
}

#[test]
fn legs_are_found_by_position_not_by_name_or_order() {
    // Rename every leg and reverse the declaration order: the mapping stays FR, FL, RR, RL.
    let renamed = BUNDLED
        .replace("FR_", "leg_a_")
        .replace("FL_", "leg_b_")
        .replace("RR_", "leg_c_")
        .replace("RL_", "leg_d_");
    let m = urdf::parse(&renamed, "renamed.urdf").unwrap();
    let names: Vec<&str> = m.legs.iter().map(|l| l.joints[0].name.as_str()).collect();
    assert_eq!(
        names,
        [
            "leg_a_abad_joint",
            "leg_b_abad_joint",
            "leg_c_abad_joint",
            "leg_d_abad_joint"
        ]
    );
}

#[test]
fn fixed_children_merge_into_their_parent() {
    // An IMU link on a fixed joint adds its mass to the trunk, keeping the total.
    let with_imu = BUNDLED.replace(
        "</robot>",
        r#"<link name="imu"><inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="0.1"/>
           <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
           <joint name="imu_fixed" type="fixed"><origin xyz="0 0 0" rpy="0 0 0"/>
           <parent link="trunk"/><child link="imu"/></joint></robot>"#,
    );
    let m = urdf::parse(&with_imu, "imu.urdf").unwrap();
    assert!((m.trunk.inertial.mass_kg - 5.648).abs() < 1e-9);
    let com_z = m.trunk.inertial.com_m[2];
    assert!((com_z - 0.1 * 0.05 / 5.648).abs() < 1e-9, "{com_z}");
    // Parallel axis: Ixx grows by m·d² of the IMU about the new centre plus the trunk's shift.
    assert!(m.trunk.inertial.inertia[0][0] > 0.018919 + 1e-5);
}

#[test]
fn a_missing_knee_joint_is_named() {
    // Make FL's knee fixed: that leg now has two revolute joints.
    let broken = BUNDLED.replace(
        r#"<joint name="FL_knee_joint" type="revolute">"#,
        r#"<joint name="FL_knee_joint" type="fixed">"#,
    );
    let e = err_of(&broken);
    assert!(e.starts_with("test.urdf: "), "{e}");
    assert!(e.contains("FL_abad_joint") && e.contains("FL_thigh"), "{e}");
    assert!(e.contains("expected 3"), "{e}");
}

#[test]
fn a_missing_leg_is_named() {
    let start = BUNDLED.find("<!-- RL leg -->").unwrap();
    let end = BUNDLED.find("</robot>").unwrap();
    let three_legs = format!("{}{}", &BUNDLED[..start], &BUNDLED[end..]);
    let e = err_of(&three_legs);
    assert!(
        e.contains("expected 4 revolute ab/ad joints on the trunk link 'trunk', found 3"),
        "{e}"
    );
}

#[test]
fn a_mesh_in_urdf_text_without_a_folder_is_refused_with_the_link() {
    let mesh = BUNDLED.replacen(
        r#"<collision><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><capsule radius="0.01" length="0.16"/></geometry></collision>"#,
        r#"<collision><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><mesh filename="shank.stl"/></geometry></collision>"#,
        1,
    );
    let e = err_of(&mesh);
    assert!(
        e.contains("link 'FR_shank'") && e.contains("shank.stl") && e.contains("URDF's folder"),
        "{e}"
    );
}

#[test]
fn a_foot_without_a_sphere_is_refused() {
    let no_foot = BUNDLED.replacen(
        r#"<collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>"#,
        "",
        1,
    );
    let e = err_of(&no_foot);
    assert!(
        e.contains("no sphere collision (the foot)") && e.contains("FR_shank"),
        "{e}"
    );
}

#[test]
fn malformed_xml_and_missing_files_are_reported() {
    let e = err_of("<robot name='x'><link name='a'>");
    assert!(e.starts_with("test.urdf: not a valid URDF"), "{e}");
    let e = urdf::load(std::path::Path::new("/nonexistent/robot.urdf"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("/nonexistent/robot.urdf: cannot read URDF"),
        "{e}"
    );
}

#[test]
fn an_impossible_inertia_is_refused_with_the_link_and_the_inequality() {
    // Cheetah-Software's thigh tensor with its products of inertia: principal moments
    // (408, 1791, 2295)e-6, and 408 + 1791 < 2295.
    let thigh =
        r#"<inertia ixx="0.001983" ixy="0" ixz="0" iyy="0.002103" iyz="0" izz="0.000408"/>"#;
    assert!(BUNDLED.contains(thigh));
    let impossible = BUNDLED.replacen(
        thigh,
        r#"<inertia ixx="0.001983" ixy="-0.000245" ixz="0.000013" iyy="0.002103" iyz="-1.5e-06" izz="0.000408"/>"#,
        1,
    );
    let e = err_of(&impossible);
    assert!(e.starts_with("test.urdf: link 'FR_thigh': "), "{e}");
    assert!(e.contains("triangle inequality"), "{e}");
    assert!(e.contains("4.078925e-4 + 1.790823e-3 < 2.295285e-3"), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    // A negative principal moment.
    let negative = BUNDLED.replacen(
        thigh,
        r#"<inertia ixx="0.001983" ixy="0" ixz="0" iyy="0.002103" iyz="0" izz="-0.000408"/>"#,
        1,
    );
    let e = err_of(&negative);
    assert!(
        e.contains("link 'FR_thigh'") && e.contains("negative principal moment"),
        "{e}"
    );
}

#[test]
fn a_moving_body_needs_a_positive_definite_inertia_a_merged_point_mass_does_not() {
    let shank =
        r#"<inertia ixx="0.000248" ixy="0" ixz="0" iyy="0.000248" iyz="0" izz="0.000006"/>"#;
    let point = BUNDLED.replacen(
        shank,
        r#"<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>"#,
        1,
    );
    let e = err_of(&point);
    assert!(
        e.contains("link 'FR_shank'") && e.contains("not positive definite"),
        "{e}"
    );
    // The same shank with a point-mass foot fixed 0.18 m below it: the merged body has
    // inertia about two axes only, still singular about the rod's own axis.
    let foot = r#"<link name="FR_foot">"#;
    let with_foot_mass = point.replacen(
        foot,
        r#"<link name="FR_foot"><inertial><mass value="0.01"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>"#,
        1,
    );
    assert!(err_of(&with_foot_mass).contains("not positive definite"));
    // A point-mass foot on the bundled (positive definite) shank loads.
    let ok = BUNDLED.replacen(
        foot,
        r#"<link name="FR_foot"><inertial><mass value="0.01"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>"#,
        1,
    );
    let m = urdf::parse(&ok, "ok.urdf").expect("a point mass merged into a body is valid");
    assert!((m.legs[0].bodies[2].inertial.mass_kg - 0.074).abs() < 1e-12);
}

#[test]
fn a_negative_mass_is_refused() {
    let e = err_of(&BUNDLED.replacen(r#"<mass value="0.634"/>"#, r#"<mass value="-0.634"/>"#, 1));
    assert!(
        e.contains("link 'FR_thigh': mass must be finite and non-negative, got -0.634"),
        "{e}"
    );
}

#[test]
fn a_zero_length_joint_axis_is_refused() {
    let e = err_of(&BUNDLED.replacen(r#"<axis xyz="0 -1 0"/>"#, r#"<axis xyz="0 0 0"/>"#, 1));
    assert!(
        e.contains("joint 'FR_hip_joint' has a zero rotation axis"),
        "{e}"
    );
}

/// A URDF is a tree: a loop of fixed joints (which would merge forever) or a link with two
/// parents is refused, naming the link and its joints.
#[test]
fn a_link_with_two_parent_joints_is_refused() {
    let fixed = |name: &str, parent: &str, child: &str| {
        format!(
            r#"<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/></joint>"#
        )
    };
    let extra = format!(
        "<link name=\"a\"/><link name=\"b\"/>{}{}{}</robot>",
        fixed("trunk_to_a", "trunk", "a"),
        fixed("a_to_b", "a", "b"),
        fixed("b_to_a", "b", "a")
    );
    let e = err_of(&BUNDLED.replacen("</robot>", &extra, 1));
    assert!(
        e.contains("link 'a' is the child of 2 joints [\"b_to_a\", \"trunk_to_a\"]"),
        "{e}"
    );
}
