//! An arm's kinematic tree from its URDF: the controlled joints, each with the
//! body it moves, every other joint locked (fixed joints, and movable ones held
//! at given values) and merged into the body it hangs from.

use crate::spatial::{rotation_about, rotation_from_rpy, Inertia, Transform};
use crate::urdf::{self, JointType};
use nalgebra::{Matrix3, Vector3};
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Prismatic,
}

/// One controlled joint and the body it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// The unit axis, in the joint's frame.
    pub axis: Vector3<f64>,
    /// The controlled joint whose body this one hangs from (`None`: the base).
    pub parent: Option<usize>,
    /// From the parent body's frame to this joint's frame at zero.
    pub tree: Transform,
    /// The limits of the URDF (infinite where it gives none).
    pub lower: f64,
    pub upper: f64,
    /// The spatial inertia of the body, in the joint's frame: its own link and
    /// every link locked to it.
    pub inertia: Inertia,
}

fn joint_motion(kind: JointKind, axis: Vector3<f64>, q: f64) -> Transform {
    match kind {
        JointKind::Revolute => Transform::to_child(Vector3::zeros(), rotation_about(axis, q)),
        JointKind::Prismatic => Transform::to_child(axis * q, Matrix3::identity()),
    }
}

/// A fixed-base arm: its controlled joints in order from the base out, and
/// gravity in the base frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub name: String,
    pub joints: Vec<Joint>,
    pub gravity: Vector3<f64>,
}

/// Why a URDF could not be turned into a model: which element, what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError(pub String);

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ModelError {}

fn error<T>(message: impl Into<String>) -> Result<T, ModelError> {
    Err(ModelError(message.into()))
}

/// The standard gravity of the URDF convention (z up).
pub const STANDARD_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

impl Model {
    /// Gravity, in the base frame (m/s^2).
    pub fn set_gravity(&mut self, gravity: [f64; 3]) {
        self.gravity = Vector3::from(gravity);
    }

    /// Reads a URDF file; see [`Model::from_urdf`].
    pub fn from_urdf_file(
        path: &Path,
        controlled: &[String],
        locked: &BTreeMap<String, f64>,
    ) -> Result<Model, ModelError> {
        let robot =
            urdf::read_file(path).map_err(|e| ModelError(format!("{}: {e}", path.display())))?;
        Model::from_urdf(&robot, controlled, locked)
    }

    /// The arm of `robot` moved by the joints `controlled`, listed from the base
    /// out; every other joint is fixed, or locked at its value in `locked`
    /// (0 where none is given).
    pub fn from_urdf(
        robot: &urdf::Robot,
        controlled: &[String],
        locked: &BTreeMap<String, f64>,
    ) -> Result<Model, ModelError> {
        let joint_named: HashMap<&str, &urdf::UrdfJoint> =
            robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
        for name in controlled.iter().chain(locked.keys()) {
            if !joint_named.contains_key(name.as_str()) {
                let names: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
                return error(format!(
                    "joint {name:?} is not in the URDF of {:?}; its joints are {}",
                    robot.name,
                    names.join(", ")
                ));
            }
        }
        if let Some(name) = controlled.iter().find(|n| locked.contains_key(*n)) {
            return error(format!("joint {name:?} is both controlled and locked"));
        }
        if let Some((i, name)) = controlled
            .iter()
            .enumerate()
            .find(|(i, name)| controlled[..*i].contains(name))
        {
            return error(format!("joint {name:?} is listed twice (at {i})"));
        }
        let children: HashMap<&str, Vec<&urdf::UrdfJoint>> =
            robot.joints.iter().fold(HashMap::new(), |mut map, joint| {
                map.entry(joint.parent.as_str()).or_default().push(joint);
                map
            });
        let is_child: std::collections::HashSet<&str> =
            robot.joints.iter().map(|j| j.child.as_str()).collect();
        let roots: Vec<&urdf::Link> = robot
            .links
            .iter()
            .filter(|l| !is_child.contains(l.name.as_str()))
            .collect();
        let [root] = roots.as_slice() else {
            return error(format!(
                "{:?} has {} root links; a tree has one",
                robot.name,
                roots.len()
            ));
        };
        let link_named: HashMap<&str, &urdf::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();

        // Depth first from the root: the body a link belongs to (None: the
        // base) and the transform from that body's frame to the link's frame.
        let mut found: Vec<Joint> = Vec::new();
        let mut stack = vec![(root.name.as_str(), None::<usize>, Transform::identity())];
        while let Some((link_name, body, to_link)) = stack.pop() {
            let link = link_named[link_name];
            let inertia = link_inertia(link)?;
            if let Some(body) = body {
                found[body].inertia += inertia.back(&to_link);
            }
            for joint in children.get(link_name).into_iter().flatten() {
                let origin = Transform::to_child(
                    Vector3::from(joint.origin.xyz),
                    rotation_from_rpy(joint.origin.rpy),
                );
                let to_joint = to_link.then(&origin);
                let axis = Vector3::from(joint.axis);
                let axis = if axis.norm() > 0.0 {
                    axis.normalize()
                } else {
                    axis
                };
                let kind = match joint.joint_type {
                    JointType::Revolute | JointType::Continuous => Some(JointKind::Revolute),
                    JointType::Prismatic => Some(JointKind::Prismatic),
                    JointType::Fixed => None,
                    ref other => {
                        return error(format!(
                            "joint {:?} is {other:?}; only revolute, continuous, prismatic and fixed joints are supported",
                            joint.name
                        ))
                    }
                };
                if controlled.contains(&joint.name) {
                    let Some(kind) = kind else {
                        return error(format!(
                            "joint {:?} is fixed and cannot be controlled",
                            joint.name
                        ));
                    };
                    found.push(Joint {
                        name: joint.name.clone(),
                        kind,
                        axis,
                        parent: body,
                        tree: to_joint,
                        lower: finite_or(joint.lower, f64::NEG_INFINITY),
                        upper: finite_or(joint.upper, f64::INFINITY),
                        inertia: Inertia::zero(),
                    });
                    stack.push((
                        joint.child.as_str(),
                        Some(found.len() - 1),
                        Transform::identity(),
                    ));
                } else {
                    let value = locked.get(&joint.name).copied().unwrap_or(0.0);
                    let held = kind.map_or(Transform::identity(), |kind| {
                        joint_motion(kind, axis, value)
                    });
                    stack.push((joint.child.as_str(), body, to_joint.then(&held)));
                }
            }
        }
        order_as_listed(found, controlled, &robot.name)
    }
}

/// The joints in the order the caller listed them, which must run from the
/// base out.
fn order_as_listed(
    found: Vec<Joint>,
    controlled: &[String],
    robot: &str,
) -> Result<Model, ModelError> {
    let position: HashMap<&str, usize> = controlled
        .iter()
        .enumerate()
        .map(|(i, name)| (name.as_str(), i))
        .collect();
    let listed_index = |found_index: usize| position[found[found_index].name.as_str()];
    for (found_index, joint) in found.iter().enumerate() {
        let index = listed_index(found_index);
        if let Some(parent) = joint.parent.map(listed_index).filter(|&p| p >= index) {
            return error(format!(
                "joint {:?} is listed before {:?}, which it hangs from; list the joints from the base out",
                joint.name, controlled[parent]
            ));
        }
    }
    let mut joints: Vec<Option<Joint>> = vec![None; controlled.len()];
    for (found_index, joint) in found.iter().enumerate() {
        let index = listed_index(found_index);
        let parent = joint.parent.map(listed_index);
        let serial = if index == 0 { None } else { Some(index - 1) };
        if parent != serial {
            let from = |p: Option<usize>| {
                p.map_or("the base".to_string(), |p| format!("{:?}", controlled[p]))
            };
            return error(format!(
                "joint {:?} hangs from {}, not from {}: the controlled joints must form one serial chain from the base out",
                joint.name,
                from(parent),
                from(serial)
            ));
        }
        if joint.inertia.mass <= 0.0 {
            return error(format!(
                "joint {:?} moves no mass: its link and the links locked to it have no <inertial>",
                joint.name
            ));
        }
        joints[index] = Some(Joint {
            parent,
            ..joint.clone()
        });
    }
    Ok(Model {
        name: robot.to_string(),
        joints: joints.into_iter().flatten().collect(),
        gravity: Vector3::from(STANDARD_GRAVITY),
    })
}

fn finite_or(x: f64, otherwise: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        otherwise
    }
}

/// A link's spatial inertia in its own frame. A link with mass needs a
/// positive definite inertia about its center; one without (a frame, a
/// mount) adds nothing.
fn link_inertia(link: &urdf::Link) -> Result<Inertia, ModelError> {
    let inertial = &link.inertial;
    let [ixx, ixy, ixz, iyy, iyz, izz] = inertial.inertia;
    let in_inertial_frame = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    let mass = inertial.mass;
    if !(mass.is_finite() && mass >= 0.0) {
        return error(format!(
            "link {:?}: <mass value=\"{mass}\"/>; expected a finite number >= 0",
            link.name
        ));
    }
    if mass > 0.0 && in_inertial_frame.cholesky().is_none() {
        return error(format!(
            "link {:?}: <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/> is not positive definite; a link of mass {mass} kg needs one",
            link.name, ixx, ixy, ixz, iyy, iyz, izz
        ));
    }
    let r = rotation_from_rpy(inertial.origin.rpy);
    Ok(Inertia::from_center(
        mass,
        Vector3::from(inertial.origin.xyz),
        r * in_inertial_frame * r.transpose(),
    ))
}
