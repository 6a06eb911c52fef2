//! What can never work, found before any solve, and what looks like a slip of units.
//!
//! A path point out of the robot's reach cannot be tracked by any solver; a plan would
//! only drive the arm at full speed toward it. Under the rest-to-rest law the plan
//! starts at rest on the path, so a start whose tool is off the path's start cannot be
//! followed within the acceleration bounds either. Both are refused here, with the
//! point and the distance, instead of a plan whose every sample is flagged. Values that
//! are valid but far from what a cell uses (a sample interval of seconds, a path of
//! hundreds of metres) are answered with a warning naming the unit expected.

use super::Task;
use crate::validation::Problems;

/// Records a problem when a target of `task` lies out of its robot's reach, and, under
/// the rest-to-rest law without an approach, when the start configuration's tool is off
/// the path's start.
pub(super) fn check(p: &mut Problems, task: &Task, start_given: bool, approach: bool) {
    let robot = &task.robot;
    let travel: Vec<f64> = robot
        .joints()
        .iter()
        .map(|j| j.min.abs().max(j.max.abs()))
        .collect();
    let reach = robot.chain().reach(&travel);
    let band = task.accept.error_band;
    let out = (0..task.samples).find_map(|k| {
        let target = task.target(k);
        let beyond = (target - reach.center).norm() - reach.radius;
        (beyond > band).then_some((k, target, beyond))
    });
    if let Some((k, target, beyond)) = out {
        p.push(
            "/path",
            format!(
                "leaves the reach of '{}': its target at t = {} s, [{:.4}, {:.4}, {:.4}] m, is {beyond:.4} m beyond \
                 the {:.4} m the arm can reach from [{:.4}, {:.4}, {:.4}] m (coordinates are metres, in the robot's base frame)",
                robot.id(),
                task.time(k),
                target.x,
                target.y,
                target.z,
                reach.radius,
                reach.center.x,
                reach.center.y,
                reach.center.z,
            ),
        );
        return;
    }
    if task.law.is_rest_to_rest() && !approach {
        let tip = robot.chain().position(&task.initial_joints);
        let off = (tip - task.target(0)).norm();
        if off > band {
            p.push(
                if start_given { "/initial_joints" } else { "/path" },
                format!(
                    "under the rest_to_rest time law the plan starts at rest on the path, but the start configuration \
                     puts the tool {off:.4} m from the path's first point (error_band {band} m): start from a \
                     configuration on it, ask an \"approach\" to it, or use timing {{\"law\": \"constant\"}}, whose \
                     first samples may converge"
                ),
            );
        }
    }
}

/// Warnings for values that are valid but look like a slip of units.
pub(super) fn unit_warnings(task: &Task) -> Vec<String> {
    crate::validation::slip_of_seconds("sample_interval", task.sample_interval)
        .into_iter()
        .collect()
}
