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
//! service's URDF import and must agree with the built-in robots as well.

mod common;

use basplan::robot::UrdfRobot;
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, PI};

/// One element of a URDF chain: a joint's `origin` (xyz, rpy) and `axis`, or a fixed joint.
enum Element {
    Joint([f64; 3], [f64; 3], [f64; 3]),
    Fixed([f64; 3], [f64; 3]),
}
use Element::{Fixed, Joint};

/// URDF rpy, written out as the spec defines it: `Rz(yaw) · Ry(pitch) · Rx(roll)` about
/// fixed axes (deliberately not nalgebra's Euler helper, which the service uses).
fn rpy([r, p, y]: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), y)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), p)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), r)
}

fn place(xyz: [f64; 3], angles: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), rpy(angles))
}

fn flange_pose(chain: &[Element], q: &[f64]) -> Isometry3<f64> {
    let mut t = Isometry3::identity();
    let mut q = q.iter();
    for e in chain {
        match e {
            Joint(xyz, angles, axis) => {
                t *= place(*xyz, *angles);
                let axis = Unit::new_normalize(Vector3::from(*axis));
                t *=
                    UnitQuaternion::from_axis_angle(&axis, *q.next().expect("one angle per joint"));
            }
            Fixed(xyz, angles) => t *= place(*xyz, *angles),
        }
    }
    t
}

const Z: [f64; 3] = [0.0, 0.0, 1.0];
const NONE: [f64; 3] = [0.0; 3];

const IIWA7: &[Element] = &[
    Joint([0.0, 0.0, 0.1475], NONE, Z),
    Joint([0.0, -0.0105, 0.1925], NONE, [0.0, 1.0, 0.0]),
    Joint([0.0, 0.0105, 0.2075], NONE, Z),
    Joint([0.0, 0.0105, 0.1925], NONE, [0.0, -1.0, 0.0]),
    Joint([0.0, -0.0105, 0.2075], NONE, Z),
    Joint([0.0, -0.0707, 0.1925], NONE, [0.0, 1.0, 0.0]),
    Joint([0.0, 0.0707, 0.091], NONE, Z),
    Fixed([0.0, 0.0, 0.035], NONE),
];

const IIWA14: &[Element] = &[
    Joint([0.0, 0.0, 0.1475], NONE, Z),
    Joint([0.0, -0.01, 0.2125], NONE, [0.0, 1.0, 0.0]),
    Joint([0.0, 0.01, 0.228], NONE, Z),
    Joint([0.0, 0.0105, 0.192], NONE, [0.0, -1.0, 0.0]),
    Joint([0.0, -0.0105, 0.2075], NONE, Z),
    Joint([0.0, -0.0707, 0.1925], NONE, [0.0, 1.0, 0.0]),
    Joint([0.0, 0.0707, 0.091], NONE, Z),
    Fixed([0.0, 0.0, 0.035], NONE),
];

const PANDA: &[Element] = &[
    Joint([0.0, 0.0, 0.333], NONE, Z),
    Joint(NONE, [-FRAC_PI_2, 0.0, 0.0], Z),
    Joint([0.0, -0.316, 0.0], [FRAC_PI_2, 0.0, 0.0], Z),
    Joint([0.0825, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0], Z),
    Joint([-0.0825, 0.384, 0.0], [-FRAC_PI_2, 0.0, 0.0], Z),
    Joint(NONE, [FRAC_PI_2, 0.0, 0.0], Z),
    Joint([0.088, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0], Z),
    Fixed([0.0, 0.0, 0.107], NONE),
];

/// default_kinematics.yaml's roll, rounded there to 10 digits (π/2 + 3.3e-10).
#[allow(clippy::approx_constant)]
const UR_ROLL: f64 = 1.570_796_327;

/// default_kinematics.yaml keeps UR's calibration rounding (the roll above, z ≈ −2e-11 m);
/// the differences from the exact values are below 1e-9 m at the tool.
const UR5E: &[Element] = &[
    Joint([0.0, 0.0, 0.1625], NONE, Z),
    Joint(NONE, [UR_ROLL, 0.0, 0.0], Z),
    Joint([-0.425, 0.0, 0.0], NONE, Z),
    Joint([-0.3922, 0.0, 0.1333], NONE, Z),
    Joint(
        [0.0, -0.0997, -2.044881182297852e-11],
        [UR_ROLL, 0.0, 0.0],
        Z,
    ),
    Joint(
        [0.0, 0.0996, -2.042830148012698e-11],
        [1.570796326589793, PI, PI],
        Z,
    ),
    Fixed(NONE, [0.0, -FRAC_PI_2, -FRAC_PI_2]),
    Fixed(NONE, [FRAC_PI_2, 0.0, FRAC_PI_2]),
];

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

fn check(robot_id: &str, urdf: &[Element]) {
    let lib = common::library();
    let robot = lib.get(robot_id).expect("robot");
    for q in configurations(&robot, 2000) {
        let oracle = flange_pose(urdf, &q);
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
    check("kuka-iiwa7-r800", IIWA7);
}

#[test]
fn iiwa14_dh_matches_manufacturer_urdf() {
    check("kuka-iiwa14-r820", IIWA14);
}

#[test]
fn panda_modified_dh_matches_franka_description() {
    check("franka-panda", PANDA);
}

#[test]
fn ur5e_dh_matches_ur_description() {
    check("ur5e", UR5E);
}

/// A URDF file of `tests/data/` imported by the service, from `base` to its only leaf.
fn imported(file: &str, base: Option<&str>) -> basplan::robot::Robot {
    let path = format!("{}/tests/data/{file}", env!("CARGO_MANIFEST_DIR"));
    UrdfRobot {
        urdf: std::fs::read_to_string(path).expect("test URDF"),
        base_link: base.map(str::to_owned),
        tip_link: None,
        tip_offset: None,
    }
    .validate()
    .expect("the URDF imports")
}

#[test]
fn imported_urdf_equals_the_built_in_robots() {
    let lib = common::library();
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
        urdf: std::fs::read_to_string(format!(
            "{}/tests/data/kuka-iiwa7-r800.urdf",
            env!("CARGO_MANIFEST_DIR")
        ))
        .expect("test URDF"),
        base_link: Some("link_0".into()),
        tip_link: Some("link_7".into()),
        tip_offset: Some([0.1, -0.05, 0.235]),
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
    let lib = common::library();
    let r = lib.get("kuka-iiwa7-r800").expect("robot");
    let p = r.chain().position(&[0.0; 7]);
    assert!((p - Vector3::new(0.0, 0.0, 0.34 + 0.4 + 0.4 + 0.126)).norm() < 1e-12);
}
