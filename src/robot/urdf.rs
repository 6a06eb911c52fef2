//! URDF import: the serial chain from a base link to a tip link of the URDF a ROS stack
//! already has, with its joints' limits, as a [`Robot`].
//!
//! The model comes from `urdf-rs`, which reports neither line numbers nor nesting limits,
//! so one streaming pass of `xml-rs` runs first: it rejects malformed XML with the line
//! and column, refuses documents nested too deep for `urdf-rs`'s recursive passes (a
//! stack overflow would kill the process), and records each `<joint>`'s line.

use super::description::MAX_LINK_M;
use super::dynamics::{self, JointLimitEntry};
use super::{Joint, JointKind, MAX_JOINTS, Robot, defaulted_warning};
use crate::kinematics::{Chain, SerialChainBuilder};
use crate::validation::{Problems, ValidationError};
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, HashSet};
use urdf_rs::JointType;

/// Largest URDF document accepted (bytes).
pub const MAX_URDF_BYTES: usize = 4 << 20;
/// Deepest element nesting accepted; a URDF needs about six levels.
const MAX_DEPTH: usize = 64;
/// Most elements in one document.
const MAX_ELEMENTS: usize = 200_000;
/// Widest finite revolute range accepted (rad): a hundred turns, as for DH files.
const MAX_RANGE_RAD: f64 = 200.0 * std::f64::consts::PI;

/// A robot given as URDF: the document, and which part of its tree is the arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct UrdfRobot {
    /// The URDF document as XML text (xacro expanded). Mimic, floating and planar joints
    /// may appear elsewhere in the tree, not between `base_link` and `tip_link`.
    pub urdf: String,
    /// First link of the chain; default the root link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_link: Option<String>,
    /// Last link of the chain, whose frame carries the end effector; default the only
    /// leaf link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_link: Option<String>,
    /// The end-effector point in the tip link's frame (m); default its origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_offset: Option<[f64; 3]>,
    /// Acceleration and jerk limits (and narrower position or speed limits) by joint
    /// name, as a ros2_control / MoveIt `joint_limits.yaml`'s `joint_limits` map. Joints
    /// without them take the defaults, with a warning; joints off the chain are ignored,
    /// a name of no joint of the URDF (a typo) is refused.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_limits: Option<BTreeMap<String, JointLimitEntry>>,
}

/// Why the streaming pass refused a document.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OutlineError {
    /// Not well-formed XML.
    #[error("malformed XML at line {line}, column {column}: {message}")]
    Malformed {
        /// 1-based line.
        line: u64,
        /// 1-based column.
        column: u64,
        /// The parser's message.
        message: String,
    },
    /// Nested deeper than `urdf-rs`'s recursive passes can take.
    #[error("line {line}: elements nested deeper than {MAX_DEPTH} levels")]
    TooDeep {
        /// Where.
        line: u64,
    },
    /// More elements than a robot needs.
    #[error("line {line}: more than {MAX_ELEMENTS} elements")]
    TooMany {
        /// Where.
        line: u64,
    },
    /// The root is not `<robot>`.
    #[error("line {line}: the root element must be <robot>, not <{name}>")]
    WrongRoot {
        /// Where.
        line: u64,
        /// The root's name.
        name: String,
    },
}

/// Where each `<joint>` starts (1-based line), from the streaming pass.
struct Outline {
    joint_lines: HashMap<String, u64>,
}

impl Outline {
    /// Checks the document is well-formed XML with a `<robot>` root, within the size
    /// limits, and notes the line of every joint.
    fn read(text: &str) -> Result<Self, OutlineError> {
        use xml::common::Position as _;
        use xml::reader::{EventReader, XmlEvent};
        let mut reader = EventReader::new(text.as_bytes());
        let (mut depth, mut elements) = (0usize, 0usize);
        let mut joint_lines = HashMap::new();
        loop {
            let event = reader.next().map_err(|e| {
                let at = e.position();
                OutlineError::Malformed {
                    line: at.row + 1,
                    column: at.column + 1,
                    message: e.msg().to_owned(),
                }
            })?;
            let line = reader.position().row + 1;
            match event {
                XmlEvent::StartElement {
                    name, attributes, ..
                } => {
                    depth += 1;
                    elements += 1;
                    if depth > MAX_DEPTH {
                        return Err(OutlineError::TooDeep { line });
                    }
                    if elements > MAX_ELEMENTS {
                        return Err(OutlineError::TooMany { line });
                    }
                    if depth == 1 && name.local_name != "robot" {
                        return Err(OutlineError::WrongRoot {
                            line,
                            name: name.local_name,
                        });
                    }
                    if depth == 2
                        && name.local_name == "joint"
                        && let Some(a) = attributes.iter().find(|a| a.name.local_name == "name")
                    {
                        joint_lines.entry(a.value.clone()).or_insert(line);
                    }
                }
                XmlEvent::EndElement { .. } => depth -= 1,
                XmlEvent::EndDocument => return Ok(Self { joint_lines }),
                _ => {}
            }
        }
    }

    /// `joint 'name' (line N)`, for messages.
    fn joint(&self, name: &str) -> String {
        match self.joint_lines.get(name) {
            Some(line) => format!("joint '{name}' (line {line})"),
            None => format!("joint '{name}'"),
        }
    }
}

impl UrdfRobot {
    /// Whether a JSON robot object (inline in a request, or a robot file) is a URDF robot
    /// rather than a DH description: it has a `urdf` member.
    pub fn describes(value: &serde_json::Value) -> bool {
        value.get("urdf").is_some()
    }

    /// Checks the document and the chain and builds the robot; errors point into this
    /// object (`/urdf`, `/base_link`, `/tip_link`, `/tip_offset`). The robot's id is made
    /// from the URDF's `name`.
    pub fn validate(&self) -> Result<Robot, ValidationError> {
        self.validate_as(None)
    }

    /// As [`UrdfRobot::validate`], with the id given (a file's stem).
    pub(crate) fn validate_as(&self, id: Option<&str>) -> Result<Robot, ValidationError> {
        let fail = |m: String| ValidationError::one("/urdf", m);
        if self.urdf.len() > MAX_URDF_BYTES {
            return Err(fail(format!(
                "must be at most {MAX_URDF_BYTES} bytes (got {})",
                self.urdf.len()
            )));
        }
        let outline = Outline::read(&self.urdf).map_err(|e| fail(e.to_string()))?;
        let model = urdf_rs::read_from_string(&self.urdf)
            .map_err(|e| fail(format!("the URDF parser (urdf-rs) rejected it: {e}")))?;
        let chain = Tree::new(&model, &outline)?
            .chain(self.base_link.as_deref(), self.tip_link.as_deref())?;
        let mut p = Problems::default();
        let tool = self
            .tip_offset
            .and_then(|t| p.point("/tip_offset", t, MAX_LINK_M))
            .map(Vector3::from);
        let mut builder = SerialChainBuilder::default();
        let mut joints = Vec::new();
        for j in &chain.joints {
            add_joint(&mut p, &outline, j, &mut builder, &mut joints);
        }
        let limits = self.joint_limits.as_ref();
        let defaulted = dynamics::apply(&mut p, limits, &mut joints, &model.joints);
        if p.is_clean() && joints.is_empty() {
            p.push(
                "/tip_link",
                format!(
                    "the chain from '{}' to '{}' has no moving joint",
                    chain.base, chain.tip
                ),
            );
        }
        if joints.len() > MAX_JOINTS {
            p.push(
                "/tip_link",
                format!(
                    "the chain from '{}' to '{}' has {} moving joints; at most {MAX_JOINTS}",
                    chain.base,
                    chain.tip,
                    joints.len()
                ),
            );
        }
        p.finish()?;
        let id = id.map_or_else(|| slug(&model.name), str::to_owned);
        let name = if model.name.trim().is_empty() {
            id.clone()
        } else {
            model.name.clone()
        };
        let home = joints.iter().map(|j| 0f64.clamp(j.min, j.max)).collect();
        let tool = tool.unwrap_or_else(Vector3::zeros);
        let defaulted: Vec<&str> = defaulted.iter().map(String::as_str).collect();
        let warnings = defaulted_warning(&joints, &defaulted).into_iter().collect();
        let kinematics = format!(
            "URDF robot '{}': joint origins and axes from '{}' to '{}', tip offset [{}, {}, {}] m",
            model.name, chain.base, chain.tip, tool.x, tool.y, tool.z
        );
        let sources = [
            ("kinematics", kinematics.as_str()),
            (
                "position_limits",
                "URDF <limit lower upper>; continuous joints unbounded",
            ),
            (
                "max_speeds",
                "URDF <limit velocity>; none where absent or 0",
            ),
            (
                "max_accelerations_and_jerks",
                "joint_limits (the joint_limits.yaml shape) where given; elsewhere the defaults",
            ),
            (
                "home",
                "zero position of every joint, clamped into its limits",
            ),
        ]
        .map(|(k, v)| (k.to_owned(), v.to_owned()))
        .into();
        Ok(Robot {
            id,
            name,
            joints,
            chain: Chain::Serial(builder.finish(tool)),
            home,
            sources,
            warnings,
        })
    }
}

/// A lowercase id of `a-z`, `0-9` and `-` from a URDF name.
fn slug(name: &str) -> String {
    let s: String = name
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .take(64)
        .collect();
    if s.is_empty() { "urdf".to_owned() } else { s }
}

/// The link tree of a URDF: each link's parent joint, its roots and its leaves.
struct Tree<'a> {
    parent: HashMap<&'a str, &'a urdf_rs::Joint>,
    roots: Vec<&'a str>,
    leaves: Vec<&'a str>,
    links: HashSet<&'a str>,
}

/// The joints from a base link to a tip link, base first.
struct Path<'a> {
    base: &'a str,
    tip: &'a str,
    joints: Vec<&'a urdf_rs::Joint>,
}

impl<'a> Tree<'a> {
    fn new(model: &'a urdf_rs::Robot, outline: &Outline) -> Result<Self, ValidationError> {
        let mut p = Problems::default();
        let links: HashSet<&str> = model.links.iter().map(|l| l.name.as_str()).collect();
        let mut parent: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        let mut has_child: HashSet<&str> = HashSet::new();
        for j in &model.joints {
            for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !links.contains(link.as_str()) {
                    p.push(
                        "/urdf",
                        format!(
                            "{} names {role} link '{link}', which the URDF does not define",
                            outline.joint(&j.name)
                        ),
                    );
                }
            }
            if let Some(other) = parent.insert(&j.child.link, j) {
                p.push(
                    "/urdf",
                    format!(
                        "link '{}' is the child of two joints, '{}' and '{}'; a URDF is a tree",
                        j.child.link, other.name, j.name
                    ),
                );
            }
            has_child.insert(&j.parent.link);
        }
        p.finish()?;
        let in_order = model.links.iter().map(|l| l.name.as_str());
        Ok(Self {
            roots: in_order
                .clone()
                .filter(|l| !parent.contains_key(l))
                .collect(),
            leaves: in_order.filter(|l| !has_child.contains(l)).collect(),
            parent,
            links,
        })
    }

    /// The only link in `candidates`, or the problem of there being none or several.
    fn only(candidates: &[&'a str], pointer: &str, what: &str) -> Result<&'a str, ValidationError> {
        match candidates {
            [one] => Ok(one),
            [] => Err(ValidationError::one(
                pointer,
                format!("the URDF has no {what} link"),
            )),
            many => Err(ValidationError::one(
                pointer,
                format!(
                    "is required: the URDF has {} {what} links ({}); name one",
                    many.len(),
                    many.join(", ")
                ),
            )),
        }
    }

    fn named(&self, name: &str, pointer: &str) -> Result<&'a str, ValidationError> {
        self.links.get(name).copied().ok_or_else(|| {
            let mut known: Vec<_> = self.links.iter().copied().collect();
            known.sort_unstable();
            ValidationError::one(
                pointer,
                format!("the URDF has no link '{name}'; links: {}", known.join(", ")),
            )
        })
    }

    fn chain(&self, base: Option<&str>, tip: Option<&str>) -> Result<Path<'a>, ValidationError> {
        let base = match base {
            Some(b) => self.named(b, "/base_link")?,
            None => Self::only(&self.roots, "/base_link", "root")?,
        };
        let tip = match tip {
            Some(t) => self.named(t, "/tip_link")?,
            None => Self::only(&self.leaves, "/tip_link", "leaf")?,
        };
        let mut joints = Vec::new();
        let mut at = tip;
        while at != base {
            match self.parent.get(at) {
                // A tree has fewer joints than links; more steps than that is a cycle.
                Some(j) if joints.len() <= self.parent.len() => {
                    joints.push(*j);
                    at = &j.parent.link;
                }
                Some(_) => {
                    return Err(ValidationError::one(
                        "/urdf",
                        format!("the joints above link '{tip}' form a cycle"),
                    ));
                }
                None => {
                    return Err(ValidationError::one(
                        "/base_link",
                        format!("link '{base}' is not an ancestor of the tip link '{tip}'"),
                    ));
                }
            }
        }
        joints.reverse();
        Ok(Path { base, tip, joints })
    }
}

/// The rigid placement of a joint's `origin` (URDF rpy: roll about x, then pitch about y,
/// then yaw about z, all about fixed axes).
fn origin(p: &mut Problems, what: &str, pose: &urdf_rs::Pose) -> Option<Isometry3<f64>> {
    let (xyz, rpy) = (pose.xyz.0, pose.rpy.0);
    if xyz.iter().any(|v| !v.is_finite() || v.abs() > MAX_LINK_M)
        || rpy.iter().any(|v| !v.is_finite() || v.abs() > 100.0)
    {
        p.push(
            "/urdf",
            format!("{what}: origin xyz must be finite and within ±{MAX_LINK_M} m, rpy finite (got xyz {xyz:?}, rpy {rpy:?})"),
        );
        return None;
    }
    Some(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

/// Adds one chain joint to the builder (fixed joints only move the frame) and, for a
/// moving one, its limits to `joints`; records what makes it unplannable.
fn add_joint(
    p: &mut Problems,
    outline: &Outline,
    j: &urdf_rs::Joint,
    builder: &mut SerialChainBuilder,
    joints: &mut Vec<Joint>,
) {
    let what = outline.joint(&j.name);
    if let Some(m) = &j.mimic {
        p.push(
            "/urdf",
            format!(
                "{what} mimics '{}': a mimic joint's value follows another joint, so it cannot be planned on its own; make it fixed or end the chain before it",
                m.joint
            ),
        );
        return;
    }
    let kind = match j.joint_type {
        JointType::Fixed => {
            if let Some(o) = origin(p, &what, &j.origin) {
                builder.fixed(o);
            }
            return;
        }
        JointType::Revolute | JointType::Continuous => JointKind::Revolute,
        JointType::Prismatic => JointKind::Prismatic,
        JointType::Floating | JointType::Planar | JointType::Spherical => {
            let t = format!("{:?}", j.joint_type).to_lowercase();
            p.push(
                "/urdf",
                format!(
                    "{what} is {t}: a planned chain may hold only fixed, revolute, continuous and prismatic joints, because each joint must be one value the planner chooses"
                ),
            );
            return;
        }
    };
    let axis = Vector3::from(j.axis.xyz.0);
    let Some(axis) = (axis.iter().all(|v| v.is_finite()))
        .then(|| Unit::try_new(axis, 1e-9))
        .flatten()
    else {
        p.push(
            "/urdf",
            format!(
                "{what}: axis must be a finite non-zero vector (got {:?})",
                j.axis.xyz.0
            ),
        );
        return;
    };
    let Some(o) = origin(p, &what, &j.origin) else {
        return;
    };
    builder.fixed(o).joint(axis, kind);
    let (lo, hi) = if j.joint_type == JointType::Continuous {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        (j.limit.lower, j.limit.upper)
    };
    let unit = kind.unit();
    let max = if kind == JointKind::Prismatic {
        MAX_LINK_M
    } else {
        MAX_RANGE_RAD
    };
    let bounded = |v: f64| v.is_infinite() || v.abs() <= max;
    // NaN fails `lo < hi` too, so a limit the parser let through as NaN is refused here.
    let ordered = lo < hi;
    if !ordered || !bounded(lo) || !bounded(hi) {
        p.push(
            "/urdf",
            format!(
                "{what}: needs <limit lower=\"…\" upper=\"…\"> with lower < upper, each within ±{max} {unit} (got [{lo}, {hi}])"
            ),
        );
        return;
    }
    let v = j.limit.velocity;
    if !(v.is_finite() && v >= 0.0) {
        p.push(
            "/urdf",
            format!(
                "{what}: <limit velocity> must be a finite number >= 0 ({unit}/s; 0 or absent: no speed cap), got {v}"
            ),
        );
        return;
    }
    let (max_acceleration, max_jerk) = dynamics::defaults(kind);
    joints.push(Joint {
        name: j.name.clone(),
        kind,
        min: lo,
        max: hi,
        max_speed: (v > 0.0).then_some(v),
        max_acceleration,
        max_jerk,
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm(joint2: &str) -> UrdfRobot {
        UrdfRobot {
            urdf: format!(
                r#"<robot name="Test Arm">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="1.5"/>
  </joint>
{joint2}
  <joint name="flange" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="0 0 0.1"/></joint>
</robot>"#
            ),
            base_link: None,
            tip_link: None,
            tip_offset: None,
            joint_limits: None,
        }
    }

    const SLIDE: &str = r#"  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="l2"/><origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.5" effort="10" velocity="0.25"/>
  </joint>"#;

    #[test]
    fn a_revolute_prismatic_chain_with_its_limits() {
        let r = arm(SLIDE).validate().expect("valid");
        assert_eq!(r.id(), "test-arm");
        assert_eq!(r.joint_names(), ["j1", "j2"]);
        assert_eq!(r.joints()[1].kind, JointKind::Prismatic);
        assert_eq!((r.joints()[1].min, r.joints()[1].max), (0.0, 0.5));
        assert_eq!(r.joints()[0].max_speed, Some(1.5));
        // j2 slides along the l1 frame's x (its z turned by the pitch); the flange is 0.1
        // further along that axis.
        let p = r.chain().position(&[0.0, 0.2]);
        assert!((p - Vector3::new(0.5, 0.0, 0.3)).norm() < 1e-12, "{p}");
        let p = r.chain().position(&[std::f64::consts::FRAC_PI_2, 0.2]);
        assert!((p - Vector3::new(0.0, 0.5, 0.3)).norm() < 1e-12, "{p}");
    }

    #[test]
    fn problems_name_the_joint_and_its_line() {
        let floating =
            r#"  <joint name="j2" type="floating"><parent link="l1"/><child link="l2"/></joint>"#;
        let e = arm(floating).validate().expect_err("floating");
        assert_eq!(e.errors[0].pointer, "/urdf");
        assert!(
            e.errors[0]
                .message
                .contains("joint 'j2' (line 7) is floating"),
            "{e}"
        );
        let mimic = SLIDE.replace("</joint>", r#"<mimic joint="j1"/></joint>"#);
        let e = arm(&mimic).validate().expect_err("mimic");
        assert!(
            e.errors[0]
                .message
                .contains("joint 'j2' (line 7) mimics 'j1'"),
            "{e}"
        );
        let e = arm("<joint name='x' type='revolute'>")
            .validate()
            .expect_err("malformed");
        assert!(
            e.errors[0]
                .message
                .starts_with("malformed XML at line 9, column 8"),
            "{e}"
        );
    }
}
