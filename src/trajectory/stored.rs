//! A trajectory as a plan store keeps it: every column bit for bit, in postcard's compact
//! binary form (a 151-sample 7-joint plan is about 40 kB), behind a format number so that
//! a later encoding can still read what an earlier one wrote.

use super::{Execution, Trajectory};

/// The encoding this build writes: format 4, postcard of [`Trajectory`]'s fields, then
/// its [`Execution`], then its approach. It also reads format 3 (no approach after the
/// verdict), format 2 (the same fields, no verdict) and format 1, which had no
/// orientation columns either (`stored_v1.rs`); the motion of formats 1 and 2 is made
/// again with this build's pieces, and their verdict is that motion's.
pub const STORED_FORMAT: u32 = 4;
/// The earlier encodings this build still reads.
const FORMAT_1: u32 = 1;
const FORMAT_2: u32 = 2;
const FORMAT_3: u32 = 3;

/// Why stored bytes are not a trajectory.
#[derive(Debug, thiserror::Error)]
pub enum StoredError {
    /// Written by another build's encoding.
    #[error("stored plan format {0} is not one this build reads (it reads 1 to {STORED_FORMAT})")]
    Format(u32),
    /// Not postcard of a trajectory (truncated or damaged).
    #[error("stored plan does not decode: {0}")]
    Decode(#[from] postcard::Error),
    /// Decodes, but its columns disagree in length.
    #[error("stored plan is inconsistent: {0}")]
    Inconsistent(&'static str),
}

impl Trajectory {
    /// The trajectory in the store's encoding ([`STORED_FORMAT`]).
    pub fn to_stored(&self) -> Vec<u8> {
        // Encoding plain vectors, strings and numbers into memory cannot fail.
        postcard::to_stdvec(&(self, &self.execution, &self.approach)).unwrap_or_default()
    }

    /// Reads what [`Trajectory::to_stored`] wrote in `format`, checking that every column
    /// has the length the others imply, so that a damaged row is an error here rather than
    /// a panic in a stream later.
    pub fn from_stored(format: u32, bytes: &[u8]) -> Result<Self, StoredError> {
        let (mut t, execution): (Trajectory, Option<Execution>) = match format {
            STORED_FORMAT => {
                let (mut t, execution, approach): (Trajectory, _, _) = postcard::from_bytes(bytes)?;
                t.approach = approach;
                (t, Some(execution))
            }
            FORMAT_3 => {
                let (t, execution) = postcard::from_bytes(bytes)?;
                (t, Some(execution))
            }
            FORMAT_2 => (postcard::from_bytes(bytes)?, None),
            FORMAT_1 => (
                postcard::from_bytes::<super::stored_v1::TrajectoryV1>(bytes)?.into(),
                None,
            ),
            other => return Err(StoredError::Format(other)),
        };
        let n = t.error.len();
        let cells = n * t.dof;
        let checks = [
            (t.joint_names.len() == t.dof, "joint names"),
            (t.joint_units.len() == t.dof, "joint units"),
            (t.joints.len() == cells, "joints"),
            (t.state_q.len() == cells, "motion positions"),
            (t.state_v.len() == cells, "motion velocities"),
            (t.state_a.len() == cells, "motion accelerations"),
            (t.velocity_limit.len() == cells, "velocity limits"),
            (t.position.len() == n && t.target.len() == n, "positions"),
            (t.flagged.len() == n, "flags"),
            (
                t.orientation.len() == t.orientation_error.len()
                    && (t.orientation.is_empty() || t.orientation.len() == n)
                    && t.orientation.is_empty() != t.orientation_band.is_some(),
                "orientations",
            ),
            (t.motion.samples == n, "sample count"),
            (t.motion.positions.len() == t.dof, "position limits"),
            (t.motion.acceleration.len() == t.dof, "acceleration limits"),
            (t.motion.jerk.len() == t.dof, "jerk limits"),
        ];
        if let Some((_, what)) = checks.iter().find(|(ok, _)| !ok) {
            return Err(StoredError::Inconsistent(what));
        }
        match execution {
            Some(e) => t.execution = e,
            None => t.rebuild_motion(),
        }
        Ok(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Limits, PlanRequest, RobotLibrary};

    fn planned() -> Trajectory {
        let request = PlanRequest::from_json(include_str!("../../examples/iiwa7-line.json"))
            .expect("request");
        let library = RobotLibrary::built_in().expect("robots");
        let task = request
            .validate(&library, &Limits::default())
            .expect("task");
        crate::plan(&task, &std::sync::atomic::AtomicBool::new(false)).expect("plan")
    }

    #[test]
    fn a_stored_plan_reads_back_bit_for_bit() {
        let t = planned();
        let back = Trajectory::from_stored(STORED_FORMAT, &t.to_stored()).expect("decode");
        let json = |t: &Trajectory| serde_json::to_string(&t.body(None)).expect("json");
        assert_eq!(json(&back), json(&t));
        assert_eq!(back.state_q, t.state_q);
        assert_eq!(back.motion, t.motion);
    }

    #[test]
    fn a_plan_of_format_2_reads_back_with_its_verdict_found_again() {
        // Format 2 is the same fields without the verdict after them.
        let t = planned();
        let bytes = postcard::to_stdvec(&t).expect("encode");
        let back = Trajectory::from_stored(FORMAT_2, &bytes).expect("decode");
        assert_eq!(back.execution(), &Execution::EXECUTABLE);
        assert_eq!(back.state_q, t.state_q);
        // The verdict this build stores is read back as it was.
        let mut refused = t.clone();
        refused.set_execution(Execution::judge(Some(1.5), None));
        let back = Trajectory::from_stored(STORED_FORMAT, &refused.to_stored()).expect("decode");
        assert_eq!(back.execution(), refused.execution());
        assert!(!back.execution().executable);
    }

    #[test]
    fn a_plan_keeps_its_approach_and_one_of_format_3_reads_back_without_one() {
        let mut t = planned();
        let approach = super::super::ApproachSummary {
            duration: 1.25,
            samples: 25,
        };
        t.set_approach(Some(approach));
        let back = Trajectory::from_stored(STORED_FORMAT, &t.to_stored()).expect("decode");
        assert_eq!(back.approach(), Some(&approach));
        // Format 3 is the fields and the verdict, with nothing after them.
        let bytes = postcard::to_stdvec(&(&t, &t.execution)).expect("encode");
        let back = Trajectory::from_stored(FORMAT_3, &bytes).expect("decode");
        assert_eq!(back.approach(), None);
        assert_eq!(back.execution(), t.execution());
    }

    #[test]
    fn damaged_bytes_are_an_error() {
        let bytes = planned().to_stored();
        assert!(Trajectory::from_stored(STORED_FORMAT, &bytes[..bytes.len() / 2]).is_err());
        assert!(matches!(
            Trajectory::from_stored(STORED_FORMAT + 1, &bytes),
            Err(StoredError::Format(_))
        ));
    }
}
