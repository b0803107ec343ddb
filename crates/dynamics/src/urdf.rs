//! The part of a URDF file the dynamics needs: links with their inertial
//! properties, and joints with their type, parent, child, origin, axis and
//! position limits. Geometry, materials, transmissions and every other
//! element are skipped.

use quick_xml::events::{BytesStart, Event};
use std::path::Path;

/// A robot as its URDF file describes it, links and joints in file order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Robot {
    pub name: String,
    pub links: Vec<Link>,
    pub joints: Vec<UrdfJoint>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    /// Zero mass and inertia where the link has no `<inertial>`.
    pub inertial: Inertial,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct Inertial {
    pub origin: Pose,
    pub mass: f64,
    /// `ixx, ixy, ixz, iyy, iyz, izz` about the center of mass, in the
    /// frame of `origin`.
    pub inertia: [f64; 6],
}

/// `<origin xyz rpy>`, each zero where not given.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pose {
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    Floating,
    Planar,
}

#[derive(Debug, Clone, PartialEq)]
pub struct UrdfJoint {
    pub name: String,
    pub joint_type: JointType,
    pub parent: String,
    pub child: String,
    pub origin: Pose,
    /// `(1, 0, 0)` where the joint has no `<axis>`.
    pub axis: [f64; 3],
    /// 0 where the joint has no `<limit>` or the limit gives none.
    pub lower: f64,
    pub upper: f64,
}

/// Reads the URDF file at `path`; errors name the element and attribute.
pub fn read_file(path: &Path) -> Result<Robot, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read it: {e}"))?;
    read_str(&text)
}

/// Reads a URDF document.
pub fn read_str(text: &str) -> Result<Robot, String> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut robot: Option<Robot> = None;
    // The open elements, innermost last: an <origin> belongs to the
    // element it sits in (a joint, an <inertial>, or a <visual> skipped).
    let mut open: Vec<Vec<u8>> = Vec::new();
    let mut link: Option<Link> = None;
    let mut joint: Option<UrdfJoint> = None;
    loop {
        let event = reader.read_event().map_err(|e| {
            format!(
                "not well-formed XML at byte {}: {e}",
                reader.error_position()
            )
        })?;
        let (element, empty) = match &event {
            Event::Start(element) => (element, false),
            Event::Empty(element) => (element, true),
            Event::End(_) => {
                let closed = open.pop();
                if open.last().map(Vec::as_slice) == Some(b"robot") {
                    close(closed.as_deref(), &mut robot, &mut link, &mut joint)?;
                }
                continue;
            }
            Event::Eof if open.is_empty() => break,
            Event::Eof => {
                let name = String::from_utf8_lossy(open.last().expect("not empty"));
                return Err(format!(
                    "not well-formed XML: the file ends inside <{name}>"
                ));
            }
            _ => continue,
        };
        let name = element.local_name().as_ref().to_vec();
        let parent = open.last().map(Vec::as_slice);
        match (parent, name.as_slice()) {
            (None, b"robot") => {
                robot = Some(Robot {
                    name: optional_attribute(element, "name")?.unwrap_or_default(),
                    ..Robot::default()
                })
            }
            (Some(b"robot"), b"link") => {
                link = Some(Link {
                    name: attribute(element, "name")?,
                    inertial: Inertial::default(),
                })
            }
            (Some(b"robot"), b"joint") => {
                joint = Some(UrdfJoint {
                    name: attribute(element, "name")?,
                    joint_type: joint_type(element)?,
                    parent: String::new(),
                    child: String::new(),
                    origin: Pose::default(),
                    axis: [1.0, 0.0, 0.0],
                    lower: 0.0,
                    upper: 0.0,
                })
            }
            _ => read_inside(element, parent, &name, &mut link, &mut joint)?,
        }
        if !empty {
            open.push(name);
        } else if parent == Some(b"robot") {
            close(Some(&name), &mut robot, &mut link, &mut joint)?;
        }
    }
    let robot = robot.ok_or("no <robot> element")?;
    if let Some(joint) = robot
        .joints
        .iter()
        .find(|j| j.parent.is_empty() || j.child.is_empty())
    {
        return Err(format!(
            "joint {:?} needs <parent link=...> and <child link=...>",
            joint.name
        ));
    }
    Ok(robot)
}

/// A `<link>` or `<joint>` of the robot closed: it joins the robot.
fn close(
    element: Option<&[u8]>,
    robot: &mut Option<Robot>,
    link: &mut Option<Link>,
    joint: &mut Option<UrdfJoint>,
) -> Result<(), String> {
    let robot = robot
        .as_mut()
        .ok_or_else(|| "a <link> or <joint> outside <robot>".to_string())?;
    match element {
        Some(b"link") => robot.links.extend(link.take()),
        Some(b"joint") => robot.joints.extend(joint.take()),
        _ => {}
    }
    Ok(())
}

/// An element inside a link's `<inertial>` or inside a joint.
fn read_inside(
    element: &BytesStart,
    parent: Option<&[u8]>,
    name: &[u8],
    link: &mut Option<Link>,
    joint: &mut Option<UrdfJoint>,
) -> Result<(), String> {
    match (parent, name, link.as_mut(), joint.as_mut()) {
        (Some(b"inertial"), b"origin", Some(link), _) => link.inertial.origin = pose(element)?,
        (Some(b"inertial"), b"mass", Some(link), _) => {
            link.inertial.mass = number(element, "value")?
        }
        (Some(b"inertial"), b"inertia", Some(link), _) => {
            let mut inertia = [0.0; 6];
            for (value, key) in inertia
                .iter_mut()
                .zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"])
            {
                *value = number(element, key)?;
            }
            link.inertial.inertia = inertia;
        }
        (Some(b"joint"), b"parent", _, Some(joint)) => joint.parent = attribute(element, "link")?,
        (Some(b"joint"), b"child", _, Some(joint)) => joint.child = attribute(element, "link")?,
        (Some(b"joint"), b"origin", _, Some(joint)) => joint.origin = pose(element)?,
        (Some(b"joint"), b"axis", _, Some(joint)) => {
            joint.axis = vector(element, "xyz")?.unwrap_or([1.0, 0.0, 0.0])
        }
        (Some(b"joint"), b"limit", _, Some(joint)) => {
            joint.lower = optional_number(element, "lower")?.unwrap_or(0.0);
            joint.upper = optional_number(element, "upper")?.unwrap_or(0.0);
        }
        _ => {}
    }
    Ok(())
}

fn element_name(element: &BytesStart) -> String {
    String::from_utf8_lossy(element.local_name().as_ref()).into_owned()
}

fn optional_attribute(element: &BytesStart, key: &str) -> Result<Option<String>, String> {
    let what = || format!("<{} {key}>", element_name(element));
    match element.try_get_attribute(key) {
        Ok(Some(attribute)) => attribute
            .unescape_value()
            .map(|value| Some(value.into_owned()))
            .map_err(|e| format!("{}: {e}", what())),
        Ok(None) => Ok(None),
        Err(e) => Err(format!("{}: {e}", what())),
    }
}

fn attribute(element: &BytesStart, key: &str) -> Result<String, String> {
    optional_attribute(element, key)?
        .ok_or_else(|| format!("<{}> without the attribute {key}", element_name(element)))
}

fn optional_number(element: &BytesStart, key: &str) -> Result<Option<f64>, String> {
    optional_attribute(element, key)?
        .map(|text| {
            text.trim().parse().map_err(|_| {
                format!(
                    "<{} {key}=\"{text}\">: expected a number",
                    element_name(element)
                )
            })
        })
        .transpose()
}

fn number(element: &BytesStart, key: &str) -> Result<f64, String> {
    optional_number(element, key)?
        .ok_or_else(|| format!("<{}> without the attribute {key}", element_name(element)))
}

/// Three numbers separated by white space, if the attribute is there.
fn vector(element: &BytesStart, key: &str) -> Result<Option<[f64; 3]>, String> {
    let Some(text) = optional_attribute(element, key)? else {
        return Ok(None);
    };
    let values: Result<Vec<f64>, _> = text.split_whitespace().map(str::parse).collect();
    match values.as_deref() {
        Ok(&[x, y, z]) => Ok(Some([x, y, z])),
        _ => Err(format!(
            "<{} {key}=\"{text}\">: expected three numbers separated by spaces",
            element_name(element)
        )),
    }
}

fn pose(element: &BytesStart) -> Result<Pose, String> {
    Ok(Pose {
        xyz: vector(element, "xyz")?.unwrap_or_default(),
        rpy: vector(element, "rpy")?.unwrap_or_default(),
    })
}

fn joint_type(element: &BytesStart) -> Result<JointType, String> {
    let text = attribute(element, "type")?;
    Ok(match text.as_str() {
        "revolute" => JointType::Revolute,
        "continuous" => JointType::Continuous,
        "prismatic" => JointType::Prismatic,
        "fixed" => JointType::Fixed,
        "floating" => JointType::Floating,
        "planar" => JointType::Planar,
        other => {
            return Err(format!(
                "<joint type=\"{other}\">: expected revolute, continuous, prismatic, fixed, floating or planar"
            ))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const ARM: &str = r#"<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper">
    <visual><origin xyz="9 9 9"/></visual>
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0.5 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/>
  </joint>
  <joint name="tip" type="fixed"><parent link="upper"/><child link="end"/></joint>
  <link name="end"/>
  <transmission name="t"><joint name="shoulder"><hardwareInterface>x</hardwareInterface></joint></transmission>
</robot>"#;

    #[test]
    fn reads_links_and_joints_and_skips_the_rest() {
        let robot = read_str(ARM).unwrap();
        assert_eq!(robot.name, "arm");
        let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(names, ["base", "upper", "end"]);
        let upper = &robot.links[1].inertial;
        assert_eq!(upper.mass, 2.5);
        assert_eq!(upper.origin.xyz, [0.0, 0.0, 0.25]);
        assert_eq!(upper.origin.rpy, [0.0, 0.5, 0.0]);
        assert_eq!(upper.inertia, [0.1, 0.0, 0.0, 0.1, 0.0, 0.02]);
        assert_eq!(robot.links[0].inertial, Inertial::default());
        assert_eq!(robot.joints.len(), 2, "the transmission's joint is not one");
        let shoulder = &robot.joints[0];
        assert_eq!(shoulder.joint_type, JointType::Revolute);
        assert_eq!(
            (shoulder.parent.as_str(), shoulder.child.as_str()),
            ("base", "upper")
        );
        assert_eq!(shoulder.origin.xyz, [0.0, 0.0, 0.1]);
        assert_eq!(shoulder.axis, [0.0, 1.0, 0.0]);
        assert_eq!((shoulder.lower, shoulder.upper), (-2.0, 2.0));
        let tip = &robot.joints[1];
        assert_eq!(tip.axis, [1.0, 0.0, 0.0]);
        assert_eq!((tip.lower, tip.upper), (0.0, 0.0));
    }

    #[test]
    fn refusals_name_the_element_and_attribute() {
        for (from, to, expected) in [
            (
                r#"<mass value="2.5"/>"#,
                r#"<mass value="heavy"/>"#,
                r#"<mass value="heavy">: expected a number"#,
            ),
            (
                r#"<mass value="2.5"/>"#,
                "<mass/>",
                "<mass> without the attribute value",
            ),
            (r#"izz="0.02""#, "", "<inertia> without the attribute izz"),
            (
                r#"<axis xyz="0 1 0"/>"#,
                r#"<axis xyz="0 1"/>"#,
                r#"<axis xyz="0 1">: expected three numbers"#,
            ),
            (
                r#"type="revolute""#,
                r#"type="ball""#,
                r#"<joint type="ball">: expected revolute"#,
            ),
            (
                r#"<parent link="base"/>"#,
                "",
                r#"joint "shoulder" needs <parent link=...>"#,
            ),
            ("</robot>", "", "not well-formed XML"),
        ] {
            let error = read_str(&ARM.replacen(from, to, 1)).unwrap_err();
            assert!(error.contains(expected), "{to}: {error}");
        }
        assert!(read_str("<model/>")
            .unwrap_err()
            .contains("no <robot> element"));
    }
}
