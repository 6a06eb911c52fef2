//! The robots a service knows: the files in `robots/`, compiled into the binary so the
//! service runs anywhere without a data directory, plus any folder of the user's own
//! robot files read at start (`--robots-dir`).
//!
//! A robot file is a DH description (`.json`, the [`RobotDescription`] schema), a URDF
//! robot (`.json` holding a [`UrdfRobot`] object, for a chosen base, tip or tool point),
//! or a bare URDF document (`.urdf`, root to the only leaf). A URDF robot's id is its
//! file name without the extension.

use super::{Robot, RobotDescription, UrdfRobot};
use std::path::Path;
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
    (
        "franka-panda.json",
        include_str!("../../robots/franka-panda.json"),
    ),
    ("ur5e.json", include_str!("../../robots/ur5e.json")),
];

/// Robots known by id.
#[derive(Debug, Clone)]
pub struct RobotLibrary {
    robots: Vec<Arc<Robot>>,
}

/// A robot from one file's text; the error names the file and the field.
fn parse(file: &str, text: &str) -> Result<Robot, String> {
    let stem = file.rsplit_once('.').map_or(file, |(s, _)| s);
    let robot = if file.ends_with(".urdf") {
        let urdf = UrdfRobot {
            urdf: text.to_owned(),
            base_link: None,
            tip_link: None,
            tip_offset: None,
        };
        urdf.validate_as(Some(stem))
    } else {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format!("{file}: {e}"))?;
        if UrdfRobot::describes(&value) {
            let urdf: UrdfRobot =
                serde_json::from_value(value).map_err(|e| format!("{file}: {e}"))?;
            urdf.validate_as(Some(stem))
        } else {
            let desc: RobotDescription =
                serde_json::from_value(value).map_err(|e| format!("{file}: {e}"))?;
            desc.validate()
        }
    };
    robot.map_err(|e| format!("{file}: {e}"))
}

impl RobotLibrary {
    /// The built-in robots. The files are part of the source tree and a test parses each,
    /// so a failure here is a build defect, reported with the file name.
    pub fn built_in() -> Result<Self, String> {
        let mut lib = Self {
            robots: Vec::with_capacity(BUILT_IN.len()),
        };
        for (file, text) in BUILT_IN {
            lib.add(file, parse(&format!("robots/{file}"), text)?)?;
        }
        Ok(lib)
    }

    /// Adds every `.json` and `.urdf` file of `dir`, in file-name order. An unreadable or
    /// invalid file, or an id already known, is an error naming the file: a service must
    /// not start with fewer robots than its operator asked for.
    pub fn with_dir(mut self, dir: &Path) -> Result<Self, String> {
        let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut files = Vec::new();
        for entry in entries {
            let path = entry.map_err(|e| format!("{}: {e}", dir.display()))?.path();
            let robot_file = path.extension().is_some_and(|x| x == "json" || x == "urdf");
            if robot_file && path.is_file() {
                files.push(path);
            }
        }
        files.sort();
        for path in files {
            let shown = path.display().to_string();
            let text = std::fs::read_to_string(&path).map_err(|e| format!("{shown}: {e}"))?;
            let name = path
                .file_name()
                .map_or(shown.clone(), |n| n.to_string_lossy().into_owned());
            let robot = parse(&name, &text).map_err(|e| format!("{}: {e}", dir.display()))?;
            self.add(&shown, robot)?;
        }
        Ok(self)
    }

    fn add(&mut self, file: &str, robot: Robot) -> Result<(), String> {
        if self.get(robot.id()).is_some() {
            return Err(format!(
                "{file}: a robot with id '{}' is already loaded",
                robot.id()
            ));
        }
        self.robots.push(Arc::new(robot));
        Ok(())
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
            [
                "five-link-planar",
                "kuka-iiwa7-r800",
                "kuka-iiwa14-r820",
                "franka-panda",
                "ur5e"
            ]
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
