//! Holds the chains of the built-in arms against independent chains built the URDF way
//! (joint origin xyz/rpy, then rotation about the joint axis) from the manufacturers'
//! description packages:
//! - KUKA iiwa 7 and 14: lbr-stack/lbr_fri_ros2_stack
//!   `lbr_description/urdf/iiwa{7,14}/iiwa{7,14}_description.xacro`, flange = `link_ee`;
//! - Franka Panda: frankaemika/franka_ros `franka_description/robots/panda_arm.xacro`,
//!   flange = `panda_link8`;
//! - UR5e: ros-industrial/universal_robot `ur_description/urdf/inc/ur_macro.xacro` with
//!   `config/ur5e/default_kinematics.yaml`, `base_link_inertia` (the controller's Base
//!   frame) to `tool0`.
//!
//! Comparing the flange pose (not only its origin) at random configurations pins every
//! joint's zero and direction, so the angles this service emits mean the same on a real
//! controller. The same chains, written as URDF files in `tests/data/`, go through the
//! service's URDF import and must agree with the built-in robots as well. The chains
//! themselves are the oracle's (`support/oracle.rs`), which every plan test uses.

use crate::support::oracle;
use crate::support::requests::{data, library};
use basplan::robot::UrdfRobot;
use nalgebra::{Isometry3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random configurations inside the robot's limits.
fn configurations(robot: &basplan::robot::Robot, n: usize) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    (0..n)
        .map(|_| {
            robot
                .joints()
                .iter()
                .map(|j| rng.random_range(j.min..=j.max))
                .collect()
        })
        .collect()
}

/// Points in the flange frame: its origin, and a tool point off every axis.
const TOOL_POINTS: [[f64; 3]; 2] = [[0.0; 3], [0.1, -0.05, 0.2]];

fn assert_same_pose(what: &str, q: &[f64], a: &Isometry3<f64>, b: &Isometry3<f64>) {
    for p in TOOL_POINTS.map(Point3::from) {
        let d = (a * p - b * p).norm();
        assert!(d < 1e-9, "{what} at {q:?}: tool point {p} differs by {d} m");
    }
}

fn check(robot_id: &str) {
    let lib = library();
    let robot = lib.get(robot_id).expect("robot");
    let arm = oracle::built_in(robot_id);
    for q in configurations(&robot, 2000) {
        let oracle = arm.pose(&q);
        assert_same_pose(robot_id, &q, &robot.chain().pose(&q), &oracle);
        let pos = robot.chain().position(&q);
        assert!(
            (pos - oracle.translation.vector).norm() < 1e-9,
            "{robot_id}: position() differs from the oracle"
        );
    }
}

#[test]
fn iiwa7_dh_matches_manufacturer_urdf() {
    check("kuka-iiwa7-r800");
}

#[test]
fn iiwa14_dh_matches_manufacturer_urdf() {
    check("kuka-iiwa14-r820");
}

#[test]
fn panda_modified_dh_matches_franka_description() {
    check("franka-panda");
}

#[test]
fn ur5e_dh_matches_ur_description() {
    check("ur5e");
}

#[test]
fn five_link_planar_matches_its_closed_form() {
    check("five-link-planar");
}

/// The oracle's own URDF reader gives the hand-written chains back from the URDF files,
/// so it can check inline URDF robots too.
#[test]
fn the_oracles_urdf_reader_agrees_with_its_chains() {
    for (file, base, id) in [
        ("kuka-iiwa7-r800.urdf", None, "kuka-iiwa7-r800"),
        ("franka-panda.urdf", None, "franka-panda"),
        ("ur5e.urdf", Some("base_link_inertia"), "ur5e"),
    ] {
        let read = oracle::from_urdf(&data(file), base, None, None);
        let written = oracle::built_in(id);
        assert_eq!(read.limits.len(), written.limits.len(), "{file}");
        for q in configurations(&library().get(id).expect("robot"), 200) {
            assert_same_pose(file, &q, &read.pose(&q), &written.pose(&q));
        }
    }
}

/// A URDF file of `tests/data/` imported by the service, from `base` to its only leaf.
fn imported(file: &str, base: Option<&str>) -> basplan::robot::Robot {
    UrdfRobot {
        urdf: data(file),
        base_link: base.map(str::to_owned),
        tip_link: None,
        tip_offset: None,
        joint_limits: None,
    }
    .validate()
    .expect("the URDF imports")
}

#[test]
fn imported_urdf_equals_the_built_in_robots() {
    let lib = library();
    for (file, base, id) in [
        ("kuka-iiwa7-r800.urdf", None, "kuka-iiwa7-r800"),
        ("franka-panda.urdf", None, "franka-panda"),
        ("ur5e.urdf", Some("base_link_inertia"), "ur5e"),
    ] {
        let urdf = imported(file, base);
        let built_in = lib.get(id).expect("robot");
        assert_eq!(urdf.dof(), built_in.dof(), "{file}");
        for (a, b) in urdf.joints().iter().zip(built_in.joints()) {
            assert!(
                (a.min - b.min).abs() < 1e-9 && (a.max - b.max).abs() < 1e-9,
                "{file}: {a:?} vs {b:?}"
            );
            let (sa, sb) = (
                a.max_speed.expect("URDF speed"),
                b.max_speed.expect("speed"),
            );
            assert!((sa - sb).abs() < 1e-9, "{file}: speed {sa} vs {sb}");
        }
        for q in configurations(&built_in, 2000) {
            let (a, b) = (urdf.chain().pose(&q), built_in.chain().pose(&q));
            assert_same_pose(file, &q, &a, &b);
            let d = (urdf.chain().position(&q) - built_in.chain().position(&q)).norm();
            assert!(d < 1e-9, "{file} at {q:?}: position differs by {d} m");
        }
    }
}

#[test]
fn a_tool_offset_moves_the_end_effector_in_the_tip_frame() {
    let plain = imported("kuka-iiwa7-r800.urdf", None);
    let mut with_tool = UrdfRobot {
        urdf: data("kuka-iiwa7-r800.urdf"),
        base_link: Some("link_0".into()),
        tip_link: Some("link_7".into()),
        tip_offset: Some([0.1, -0.05, 0.235]),
        joint_limits: None,
    };
    let tool = with_tool.validate().expect("imports");
    for q in configurations(&plain, 200) {
        let expected = plain.chain().pose(&q) * Point3::new(0.1, -0.05, 0.2);
        let d = (tool.chain().position(&q) - expected.coords).norm();
        assert!(d < 1e-12, "{q:?}: {d}");
    }
    with_tool.tip_link = Some("link_3".into());
    assert_eq!(with_tool.validate().expect("a shorter chain").dof(), 3);
}

#[test]
fn candle_pose_points_straight_up() {
    let lib = library();
    let r = lib.get("kuka-iiwa7-r800").expect("robot");
    let p = r.chain().position(&[0.0; 7]);
    assert!((p - Vector3::new(0.0, 0.0, 0.34 + 0.4 + 0.4 + 0.126)).norm() < 1e-12);
}
