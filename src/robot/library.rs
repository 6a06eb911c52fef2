//! The built-in robots: the files in `robots/`, compiled into the binary so the service
//! runs anywhere without a data directory.

use super::{Robot, RobotDescription};
use std::sync::Arc;

/// The robot files shipped with basplan, by file name.
const BUILT_IN: &[(&str, &str)] = &[
    (
        "five-link-planar.json",
        include_str!("../../robots/five-link-planar.json"),
    ),
    (
        "kuka-iiwa7-r800.json",
        include_str!("../../robots/kuka-iiwa7-r800.json"),
    ),
    (
        "kuka-iiwa14-r820.json",
        include_str!("../../robots/kuka-iiwa14-r820.json"),
    ),
];

/// Robots known by id.
#[derive(Debug, Clone)]
pub struct RobotLibrary {
    robots: Vec<Arc<Robot>>,
}

impl RobotLibrary {
    /// The built-in robots. The files are part of the source tree and a test parses each,
    /// so a failure here is a build defect, reported with the file name.
    pub fn built_in() -> Result<Self, String> {
        let mut robots = Vec::with_capacity(BUILT_IN.len());
        for (file, text) in BUILT_IN {
            let desc: RobotDescription =
                serde_json::from_str(text).map_err(|e| format!("robots/{file}: {e}"))?;
            let robot = desc.validate().map_err(|e| format!("robots/{file}: {e}"))?;
            robots.push(Arc::new(robot));
        }
        Ok(Self { robots })
    }

    /// The robot with this id.
    pub fn get(&self, id: &str) -> Option<Arc<Robot>> {
        self.robots.iter().find(|r| r.id() == id).cloned()
    }

    /// All robots, in file order.
    pub fn iter(&self) -> impl Iterator<Item = &Arc<Robot>> {
        self.robots.iter()
    }

    /// All ids, for error messages.
    pub fn ids(&self) -> Vec<&str> {
        self.robots.iter().map(|r| r.id()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_robots_load_with_sources() {
        let lib = RobotLibrary::built_in().expect("built-in robots are valid");
        assert_eq!(
            lib.ids(),
            ["five-link-planar", "kuka-iiwa7-r800", "kuka-iiwa14-r820"]
        );
        for r in lib.iter() {
            for topic in ["kinematics", "position_limits", "max_speeds", "home"] {
                assert!(
                    r.sources().get(topic).is_some_and(|s| !s.is_empty()),
                    "{} lacks a source for {topic}",
                    r.id()
                );
            }
        }
    }
}
