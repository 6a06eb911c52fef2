//! The robots a service knows: the files in `robots/`, compiled into the binary so the
//! service runs anywhere without a data directory, plus any folder of the user's own
//! robot files read at start (`--robots-dir`).
//!
//! A robot file is a DH description (`.json`, the [`RobotDescription`] schema), a URDF
//! robot (`.json` holding a [`UrdfRobot`] object, for a chosen base, tip or tool point),
//! or a bare URDF document (`.urdf`, root to the only leaf). A URDF robot's id is its
//! file name without the extension.

use super::{JointLimitsFile, Robot, RobotDescription, UrdfRobot};
use crate::ValidationError;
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

/// Why a robot file could not join the library; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// The file or folder could not be read.
    #[error("{path}: {source}")]
    Unreadable {
        /// The file or folder.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not JSON of a robot file's shape.
    #[error("{file}: {source}")]
    Shape {
        /// The file.
        file: String,
        /// The parser's message.
        source: serde_json::Error,
    },
    /// The robot it describes is invalid.
    #[error("{file}: {source}")]
    Invalid {
        /// The file.
        file: String,
        /// Every problem, by pointer into the file.
        source: ValidationError,
    },
    /// A `joint_limits.yaml` beside it is not of that shape.
    #[error("{file}: {message}")]
    Yaml {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// Its id is taken by a robot loaded earlier.
    #[error(
        "{file}: a robot with id '{id}' is already loaded (a built-in or an earlier file), and a directory robot does not replace one; give the file another name (a .urdf robot's id is its file name) or another id"
    )]
    Duplicate {
        /// The file.
        file: String,
        /// The id.
        id: String,
    },
    /// A file of a folder failed; the folder is named first.
    #[error("{dir}: {source}")]
    InFolder {
        /// The folder.
        dir: String,
        /// The file's error.
        source: Box<LibraryError>,
    },
}

/// A robot from one file's text, with the `joint_limits.yaml` beside it if any; the
/// error names the file and the field.
fn parse(file: &str, text: &str, limits: Option<JointLimitsFile>) -> Result<Robot, LibraryError> {
    let stem = file.rsplit_once('.').map_or(file, |(s, _)| s);
    let shape = |source| LibraryError::Shape {
        file: file.to_owned(),
        source,
    };
    let beside = limits.map(|l| l.joint_limits);
    let robot = if file.ends_with(".urdf") {
        let urdf = UrdfRobot {
            urdf: text.to_owned(),
            base_link: None,
            tip_link: None,
            tip_offset: None,
            joint_limits: beside,
        };
        urdf.validate_as(Some(stem))
    } else {
        let value: serde_json::Value = serde_json::from_str(text).map_err(shape)?;
        if UrdfRobot::describes(&value) {
            let mut urdf: UrdfRobot = serde_json::from_value(value).map_err(shape)?;
            if urdf.joint_limits.is_none() {
                urdf.joint_limits = beside;
            }
            urdf.validate_as(Some(stem))
        } else {
            let desc: RobotDescription = serde_json::from_value(value).map_err(shape)?;
            desc.validate()
        }
    };
    robot.map_err(|source| LibraryError::Invalid {
        file: file.to_owned(),
        source,
    })
}

/// The `<stem>.joint_limits.yaml` (or `.yml`) beside a robot file, parsed, if there is
/// one.
fn joint_limits_beside(robot_file: &Path) -> Result<Option<JointLimitsFile>, LibraryError> {
    for ext in ["joint_limits.yaml", "joint_limits.yml"] {
        let path = robot_file.with_extension(ext);
        if !path.is_file() {
            continue;
        }
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|source| LibraryError::Unreadable {
            path: shown.clone(),
            source,
        })?;
        return JointLimitsFile::from_yaml(&text)
            .map(Some)
            .map_err(|e| LibraryError::Yaml {
                file: shown,
                message: e.to_string(),
            });
    }
    Ok(None)
}

impl RobotLibrary {
    /// The built-in robots. The files are part of the source tree and a test parses each,
    /// so a failure here is a build defect, reported with the file name.
    pub fn built_in() -> Result<Self, LibraryError> {
        let mut lib = Self {
            robots: Vec::with_capacity(BUILT_IN.len()),
        };
        for (file, text) in BUILT_IN {
            lib.add(file, parse(&format!("robots/{file}"), text, None)?)?;
        }
        Ok(lib)
    }

    /// Adds every `.json` and `.urdf` file of `dir`, in file-name order; a URDF robot's
    /// `<name>.joint_limits.yaml` beside it gives its acceleration and jerk limits. An
    /// unreadable or invalid file, or an id already known, is an error naming the file:
    /// a service must not start with fewer robots than its operator asked for.
    pub fn with_dir(mut self, dir: &Path) -> Result<Self, LibraryError> {
        let unreadable = |path: &Path, source| LibraryError::Unreadable {
            path: path.display().to_string(),
            source,
        };
        let mut files = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(|e| unreadable(dir, e))? {
            let path = entry.map_err(|e| unreadable(dir, e))?.path();
            let robot_file = path.extension().is_some_and(|x| x == "json" || x == "urdf");
            if robot_file && path.is_file() {
                files.push(path);
            }
        }
        files.sort();
        for path in files {
            let text = std::fs::read_to_string(&path).map_err(|e| unreadable(&path, e))?;
            let name = path.file_name().map_or_else(
                || path.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            let limits = joint_limits_beside(&path)?;
            let robot = parse(&name, &text, limits).map_err(|e| LibraryError::InFolder {
                dir: dir.display().to_string(),
                source: Box::new(e),
            })?;
            self.add(&path.display().to_string(), robot)?;
        }
        Ok(self)
    }

    fn add(&mut self, file: &str, robot: Robot) -> Result<(), LibraryError> {
        if self.get(robot.id()).is_some() {
            return Err(LibraryError::Duplicate {
                file: file.to_owned(),
                id: robot.id().to_owned(),
            });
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
            for topic in [
                "kinematics",
                "position_limits",
                "max_speeds",
                "max_accelerations_and_jerks",
                "home",
            ] {
                assert!(
                    r.sources().get(topic).is_some_and(|s| !s.is_empty()),
                    "{} lacks a source for {topic}",
                    r.id()
                );
            }
            assert!(r.warnings().is_empty(), "{}: {:?}", r.id(), r.warnings());
        }
    }
}
