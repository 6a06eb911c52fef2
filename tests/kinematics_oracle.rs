//! Holds the DH chains of the built-in KUKA arms against an independent chain built the
//! URDF way (joint origin, then rotation about the joint axis) from the joint origins and
//! axes of lbr-stack/lbr_fri_ros2_stack `lbr_description/urdf/iiwa{7,14}/iiwa{7,14}_description.xacro`,
//! flange = `link_ee`. Comparing the flange pose (not only its origin) at random
//! configurations pins every joint's zero and direction, A7 included, so the angles this
//! service emits mean the same on a real controller.

mod common;

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `(origin xyz, axis)` of joints A1..A7, then the fixed flange offset.
struct UrdfChain {
    joints: [([f64; 3], [f64; 3]); 7],
    flange: [f64; 3],
}

const IIWA7: UrdfChain = UrdfChain {
    joints: [
        ([0.0, 0.0, 0.1475], [0.0, 0.0, 1.0]),
        ([0.0, -0.0105, 0.1925], [0.0, 1.0, 0.0]),
        ([0.0, 0.0105, 0.2075], [0.0, 0.0, 1.0]),
        ([0.0, 0.0105, 0.1925], [0.0, -1.0, 0.0]),
        ([0.0, -0.0105, 0.2075], [0.0, 0.0, 1.0]),
        ([0.0, -0.0707, 0.1925], [0.0, 1.0, 0.0]),
        ([0.0, 0.0707, 0.091], [0.0, 0.0, 1.0]),
    ],
    flange: [0.0, 0.0, 0.035],
};

const IIWA14: UrdfChain = UrdfChain {
    joints: [
        ([0.0, 0.0, 0.1475], [0.0, 0.0, 1.0]),
        ([0.0, -0.01, 0.2125], [0.0, 1.0, 0.0]),
        ([0.0, 0.01, 0.228], [0.0, 0.0, 1.0]),
        ([0.0, 0.0105, 0.192], [0.0, -1.0, 0.0]),
        ([0.0, -0.0105, 0.2075], [0.0, 0.0, 1.0]),
        ([0.0, -0.0707, 0.1925], [0.0, 1.0, 0.0]),
        ([0.0, 0.0707, 0.091], [0.0, 0.0, 1.0]),
    ],
    flange: [0.0, 0.0, 0.035],
};

impl UrdfChain {
    fn flange_pose(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for ((xyz, axis), &qi) in self.joints.iter().zip(q) {
            // All joint origins in these files have rpy = 0.
            t *= Translation3::new(xyz[0], xyz[1], xyz[2]);
            let axis = Unit::new_normalize(Vector3::from(*axis));
            t *= UnitQuaternion::from_axis_angle(&axis, qi);
        }
        t * Translation3::from(Vector3::from(self.flange))
    }
}

fn check(robot_id: &str, urdf: &UrdfChain) {
    let lib = common::library();
    let robot = lib.get(robot_id).expect("robot");
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    // Points in the flange frame: its origin, and a tool point off every axis.
    let tool_points = [Point3::origin(), Point3::new(0.1, -0.05, 0.2)];
    for _ in 0..2000 {
        let q: Vec<f64> = robot
            .joints()
            .iter()
            .map(|j| rng.random_range(j.min..=j.max))
            .collect();
        let dh = robot.chain().pose(&q);
        let oracle = urdf.flange_pose(&q);
        for p in &tool_points {
            let d = (dh * p - oracle * p).norm();
            assert!(
                d < 1e-9,
                "{robot_id} at {q:?}: tool point {p} differs by {d} m"
            );
        }
        let pos = robot.chain().position(&q);
        assert!(
            (pos - oracle.translation.vector).norm() < 1e-9,
            "{robot_id}: position() differs from the oracle"
        );
    }
}

#[test]
fn iiwa7_dh_matches_manufacturer_urdf() {
    check("kuka-iiwa7-r800", &IIWA7);
}

#[test]
fn iiwa14_dh_matches_manufacturer_urdf() {
    check("kuka-iiwa14-r820", &IIWA14);
}

#[test]
fn candle_pose_points_straight_up() {
    let lib = common::library();
    let r = lib.get("kuka-iiwa7-r800").expect("robot");
    let p = r.chain().position(&[0.0; 7]);
    assert!((p - Vector3::new(0.0, 0.0, 0.34 + 0.4 + 0.4 + 0.126)).norm() < 1e-12);
}
