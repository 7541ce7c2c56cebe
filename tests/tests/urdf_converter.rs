//! `scripts/urdf_hand_to_mjcf.py`, the converter `scripts/setup` runs on the iCub's URDF, run on
//! a small URDF written here: the MJCF it writes compiles in MuJoCo and puts the bodies where
//! the URDF's kinematics (worked out by hand below) say; couplings become equalities.

use std::path::Path;
use std::process::Command;

use synergy_hands::sim::Simulation;

/// Base → (joint j1 at x = 0.1, turned by rpy (90°, 0, 90°)) link1 → (fixed, y = 0.2) tip, and
/// base → (joint j2 at z = 0.05) link2, with a mesh on link1.
const URDF: &str = r#"<robot name="toy">
  <link name="base">
    <inertial><mass value="0.2"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="link1">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.01"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0.01 0" rpy="0 0 0"/><geometry><mesh filename="package://toy/meshes/piece.obj" scale="1 1 1"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material></visual>
    <collision><origin xyz="0 0.01 0" rpy="0 0 0"/><geometry><mesh filename="package://toy/meshes/piece.obj" scale="1 1 1"/></geometry></collision>
  </link>
  <link name="tip"/>
  <link name="link2">
    <inertial><mass value="0.01"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j1_joint" type="revolute">
    <origin xyz="0.1 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/><parent link="base"/><child link="link1"/>
    <limit lower="0" upper="1.5707963267948966" effort="1" velocity="1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <origin xyz="0 0.2 0" rpy="0 0 0"/><parent link="link1"/><child link="tip"/>
  </joint>
  <joint name="j2_joint" type="revolute">
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><parent link="base"/><child link="link2"/>
    <limit lower="-1.5707963267948966" upper="0" effort="1" velocity="1"/>
  </joint>
</robot>
"#;

/// A tetrahedron.
const OBJ: &str =
    "v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nv 0 0 0.01\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

fn convert(dir: &Path, extra: &[&str]) -> std::process::Output {
    Command::new("python3")
        .arg(synergy_tests::repo_root().join("scripts/urdf_hand_to_mjcf.py"))
        .arg(dir.join("toy/robot.urdf"))
        .arg("base")
        .arg(dir.join("out/hand.xml"))
        .arg(dir.join("out/meshes"))
        .args(extra)
        .output()
        .expect("python3 runs")
}

fn near(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
}

#[test]
fn a_urdf_subtree_becomes_mjcf_with_the_urdfs_kinematics_and_couplings() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::create_dir_all(dir.path().join("toy/meshes")).expect("mkdir");
    std::fs::write(dir.path().join("toy/robot.urdf"), URDF).expect("urdf");
    std::fs::write(dir.path().join("toy/meshes/piece.obj"), OBJ).expect("mesh");
    let o = convert(dir.path(), &["--couple", "j2_joint=-0.5*j1_joint"]);
    assert!(o.status.success(), "{}", synergy_tests::stderr(&o));
    assert!(
        dir.path().join("out/meshes/piece.obj").is_file(),
        "the mesh is copied"
    );
    let xml = std::fs::read_to_string(dir.path().join("out/hand.xml")).expect("written");
    // The converter writes no meshdir (the hand file gives it); a test model names it.
    let xml = xml.replacen(
        r#"<compiler angle="radian" autolimits="true"/>"#,
        &format!(
            r#"<compiler angle="radian" autolimits="true" meshdir="{}"/>"#,
            dir.path().join("out/meshes").display()
        ),
        1,
    );
    assert!(
        xml.contains(r#"<joint joint1="j2_joint" joint2="j1_joint" polycoef="0 -0.5 0 0 0"/>"#),
        "{xml}"
    );
    // One actuator, on the leader; the follower moves with it.
    assert!(
        xml.contains(r#"name="j1_motor""#) && !xml.contains(r#"name="j2_motor""#),
        "{xml}"
    );
    let mut sim = Simulation::from_mjcf_str(&xml).expect("MuJoCo compiles it");
    // j1 at 0: R = Rz(90°)·Rx(90°) takes the tip's (0, 0.2, 0) to (0, 0, 0.2), so the tip is at
    // (0.1, 0, 0.2); the other order, Rx·Rz, would give (0.1 − 0.2, 0, 0), the negative control.
    sim.set_joints(&[("j1_joint", 0.0)]).expect("joint");
    let tip = sim.body_position("tip").expect("tip body");
    assert!(near(tip, [0.1, 0.0, 0.2]), "{tip:?}");
    assert!(!near(tip, [-0.1, 0.0, 0.0]));
    // j1 at 90° about link1's z, which Rz·Rx takes to the world's x (Rx z = (0, −1, 0), and
    // Rz of that = (1, 0, 0)). Turning (0, 0, 0.2) by 90° about x gives (0, −0.2, 0).
    sim.set_joints(&[("j1_joint", std::f64::consts::FRAC_PI_2)])
        .expect("joint");
    let tip = sim.body_position("tip").expect("tip body");
    assert!(near(tip, [0.1, -0.2, 0.0]), "{tip:?}");
    // Limits, like every number, are written to 12 decimals.
    let (lo, hi) = sim.joint_range("j1_joint").expect("j1");
    assert!(
        lo == 0.0 && (hi - std::f64::consts::FRAC_PI_2).abs() < 1e-11,
        "{lo} {hi}"
    );
    assert!(near(
        sim.body_position("link2").expect("link2"),
        [0.0, 0.0, 0.05]
    ));
}

#[test]
fn bad_couplings_and_missing_links_are_refused_in_words() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::create_dir_all(dir.path().join("toy/meshes")).expect("mkdir");
    std::fs::write(dir.path().join("toy/robot.urdf"), URDF).expect("urdf");
    std::fs::write(dir.path().join("toy/meshes/piece.obj"), OBJ).expect("mesh");
    for (args, words) in [
        (
            vec!["--couple", "j3_joint=1*j1_joint"],
            "'j3_joint' is not a hinge of the subtree of 'base'",
        ),
        (
            vec!["--couple", "j2_joint=half*j1_joint"],
            "the gain 'half' is not a number",
        ),
        (
            vec!["--couple", "j2_joint"],
            "expected --couple FOLLOWER=GAIN*LEADER",
        ),
    ] {
        let o = convert(dir.path(), &args);
        assert!(!o.status.success(), "{args:?} accepted");
        assert!(
            synergy_tests::stderr(&o).contains(words),
            "{args:?}: {}",
            synergy_tests::stderr(&o)
        );
    }
    // A mesh the URDF names but the package lacks.
    std::fs::remove_file(dir.path().join("toy/meshes/piece.obj")).expect("rm");
    let o = convert(dir.path(), &[]);
    assert!(!o.status.success());
    assert!(
        synergy_tests::stderr(&o).contains("link mesh 'package://toy/meshes/piece.obj' is not at"),
        "{}",
        synergy_tests::stderr(&o)
    );
}
