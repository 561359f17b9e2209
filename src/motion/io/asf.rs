//! ASF skeletons (the Acclaim format of the CMU and HDM05 databases): units, the root's degrees of
//! freedom, each bone's rest direction, length, axis and degrees of freedom, and the hierarchy.
//!
//! Conventions, from the Acclaim specification: a bone starts where its parent ends; `direction`
//! is in the world frame of the rest pose; `axis a b c XYZ` is the bone's local frame C, built by
//! rotating about the listed axes in the listed order (the first listed acts first, so `XYZ` is
//! Rz * Ry * Rx); an AMC frame's rotations M compose the same way in `dof` order, and the bone's
//! world rotation is parent * C * M * C^-1. `:units length 0.45` means lengths and the root's
//! translation are in 1/0.45 inch.

use glam::{Mat3, Vec3};

use crate::error::TextFormat;
use crate::{Error, Result};

/// One degree of freedom of a bone (or of the root's `order`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dof {
    Translation(usize),
    Rotation(usize),
}

#[derive(Clone, Debug)]
pub(super) struct Bone {
    pub name: String,
    /// Index of the parent bone; the root (bone 0) has none.
    pub parent: Option<usize>,
    /// Unit rest direction in the world frame.
    pub direction: Vec3,
    /// In the file's length units.
    pub length: f32,
    /// The local frame C and its inverse.
    pub axis: Mat3,
    pub axis_inverse: Mat3,
    pub dofs: Vec<Dof>,
}

/// A parsed ASF skeleton. Bone 0 is the root; bones are stored parents first.
#[derive(Clone, Debug)]
pub struct Asf {
    pub(super) bones: Vec<Bone>,
    /// Metres per length unit of the file.
    pub(super) metres_per_unit: f32,
    /// Radians per angle unit of the file.
    pub(super) radians_per_unit: f32,
}

/// The rotation about `axis` (0 = x) by `radians`.
pub(super) fn axis_rotation(axis: usize, radians: f32) -> Mat3 {
    match axis {
        0 => Mat3::from_rotation_x(radians),
        1 => Mat3::from_rotation_y(radians),
        _ => Mat3::from_rotation_z(radians),
    }
}

fn error(line: usize, problem: impl Into<String>) -> Error {
    Error::malformed(TextFormat::Asf, line, problem)
}

/// The word as a finite number.
pub(super) fn finite(word: &str) -> Option<f32> {
    word.parse::<f32>().ok().filter(|v| v.is_finite())
}

fn numbers<const N: usize>(line: usize, words: &[&str], what: &str) -> Result<[f32; N]> {
    if words.len() < N {
        return Err(error(line, format!("'{what}' needs {N} numbers, found {}", words.len())));
    }
    let mut values = [0.0; N];
    for (value, word) in values.iter_mut().zip(words) {
        *value = finite(word).ok_or_else(|| error(line, format!("'{what}': '{word}' is not a finite number")))?;
    }
    Ok(values)
}

/// The axis letters of an order such as `XYZ`.
fn axis_order(line: usize, order: &str) -> Result<Vec<usize>> {
    let axes: Vec<usize> = order
        .chars()
        .map(|c| match c.to_ascii_lowercase() {
            'x' => Ok(0),
            'y' => Ok(1),
            'z' => Ok(2),
            _ => Err(error(line, format!("axis order '{order}' is not made of X, Y and Z"))),
        })
        .collect::<Result<_>>()?;
    if axes.len() != 3 {
        return Err(error(line, format!("axis order '{order}' does not name three axes")));
    }
    Ok(axes)
}

/// The frame of `angles` (x, y, z, in radians) rotated about the axes in `order`, first listed first.
fn frame(angles: [f32; 3], order: &[usize]) -> Mat3 {
    order.iter().fold(Mat3::IDENTITY, |frame, &axis| axis_rotation(axis, angles[axis]) * frame)
}

fn dof(line: usize, word: &str) -> Result<Dof> {
    Ok(match word.to_ascii_lowercase().as_str() {
        "tx" => Dof::Translation(0),
        "ty" => Dof::Translation(1),
        "tz" => Dof::Translation(2),
        "rx" => Dof::Rotation(0),
        "ry" => Dof::Rotation(1),
        "rz" => Dof::Rotation(2),
        other => return Err(error(line, format!("unsupported degree of freedom '{other}'"))),
    })
}

/// A bone as read, before the hierarchy places it.
#[derive(Default)]
struct BoneEntry {
    line: usize,
    name: Option<String>,
    direction: Option<Vec3>,
    length: Option<f32>,
    axis: Option<([f32; 3], Vec<usize>)>,
    dofs: Vec<Dof>,
}

#[derive(Clone, Copy, PartialEq)]
enum Section {
    Header,
    Units,
    Root,
    Bones,
    Hierarchy,
    Skipped,
}

impl Asf {
    pub fn parse(text: &str) -> Result<Self> {
        let mut section = Section::Header;
        let mut length_multiplier = 1.0f32;
        let mut radians_per_unit = 1.0f32.to_radians();
        let mut root_dofs: Option<Vec<Dof>> = None;
        let mut root_order = vec![0, 1, 2];
        let mut root_orientation = [0.0f32; 3];
        let mut entries: Vec<BoneEntry> = Vec::new();
        let mut current: Option<BoneEntry> = None;
        let mut children: Vec<(usize, String, Vec<String>)> = Vec::new();
        let mut last_line = 0;
        for (index, content) in text.lines().enumerate() {
            let line = index + 1;
            last_line = line;
            let content = content.split('#').next().unwrap_or_default();
            let words: Vec<&str> = content.split_whitespace().collect();
            let Some(&keyword) = words.first() else { continue };
            if let Some(name) = keyword.strip_prefix(':') {
                if current.is_some() {
                    return Err(error(line, "a bone's 'begin' has no 'end'"));
                }
                section = match name {
                    "units" => Section::Units,
                    "root" => Section::Root,
                    "bonedata" => Section::Bones,
                    "hierarchy" => Section::Hierarchy,
                    "version" | "name" | "documentation" => Section::Skipped,
                    other => return Err(error(line, format!("unknown section ':{other}'"))),
                };
                continue;
            }
            let rest = &words[1..];
            match section {
                Section::Header | Section::Skipped => {}
                Section::Units => match keyword {
                    "length" => {
                        let [value] = numbers::<1>(line, rest, "length")?;
                        if value <= 0.0 {
                            return Err(error(line, format!("length multiplier {value} is not positive")));
                        }
                        length_multiplier = value;
                    }
                    "angle" => {
                        radians_per_unit = match rest.first().copied() {
                            Some("deg") => 1.0f32.to_radians(),
                            Some("rad") => 1.0,
                            other => return Err(error(line, format!("angle unit {other:?} is neither deg nor rad"))),
                        }
                    }
                    _ => {}
                },
                Section::Root => match keyword {
                    "order" => root_dofs = Some(rest.iter().map(|w| dof(line, w)).collect::<Result<_>>()?),
                    "axis" => root_order = axis_order(line, rest.first().copied().unwrap_or_default())?,
                    "orientation" => root_orientation = numbers::<3>(line, rest, "orientation")?,
                    "position" => {
                        numbers::<3>(line, rest, "position")?;
                    }
                    other => return Err(error(line, format!("unknown root field '{other}'"))),
                },
                Section::Bones => match (keyword, current.as_mut()) {
                    ("begin", None) => current = Some(BoneEntry { line, ..Default::default() }),
                    ("begin", Some(_)) => return Err(error(line, "'begin' inside a bone")),
                    ("end", Some(_)) => entries.push(current.take().expect("a bone is open")),
                    (_, None) => return Err(error(line, format!("'{keyword}' outside a bone's begin/end"))),
                    ("name", Some(bone)) => {
                        let name = rest.first().ok_or_else(|| error(line, "a bone's name is missing"))?;
                        bone.name = Some(name.to_string());
                    }
                    ("direction", Some(bone)) => {
                        let direction = Vec3::from(numbers::<3>(line, rest, "direction")?);
                        if direction.length() < 1e-6 {
                            return Err(error(line, "a bone's direction is zero"));
                        }
                        bone.direction = Some(direction.normalize());
                    }
                    ("length", Some(bone)) => bone.length = Some(numbers::<1>(line, rest, "length")?[0]),
                    ("axis", Some(bone)) => {
                        let angles = numbers::<3>(line, rest, "axis")?;
                        let order = axis_order(line, rest.get(3).copied().unwrap_or_default())?;
                        bone.axis = Some((angles, order));
                    }
                    ("dof", Some(bone)) => bone.dofs = rest.iter().map(|w| dof(line, w)).collect::<Result<_>>()?,
                    // Joint limits, masses and ids do not change the motion.
                    ("id" | "limits" | "bodymass" | "cofmass", Some(_)) => {}
                    (word, Some(_)) if word.starts_with('(') => {}
                    (other, Some(_)) => return Err(error(line, format!("unknown bone field '{other}'"))),
                },
                Section::Hierarchy => match keyword {
                    "begin" | "end" => {}
                    parent => children.push((line, parent.to_string(), rest.iter().map(|w| w.to_string()).collect())),
                },
            }
        }
        if current.is_some() {
            return Err(error(last_line, "truncated: the last bone's 'begin' has no 'end'"));
        }
        let root_dofs = root_dofs.ok_or_else(|| error(last_line, "the :root section has no 'order'"))?;
        let angles = root_orientation.map(|a| a * radians_per_unit);
        let root_axis = frame(angles, &root_order);
        let mut bones = vec![Bone {
            name: "root".into(),
            parent: None,
            direction: Vec3::Y,
            length: 0.0,
            axis: root_axis,
            axis_inverse: root_axis.transpose(),
            dofs: root_dofs,
        }];
        let mut pending: Vec<Option<Bone>> = entries
            .into_iter()
            .map(|entry| {
                let missing = |field: &str| error(entry.line, format!("bone begun here has no '{field}'"));
                let name = entry.name.clone().ok_or_else(|| missing("name"))?;
                let (angles, order) = entry.axis.ok_or_else(|| missing("axis"))?;
                let axis = frame(angles.map(|a| a * radians_per_unit), &order);
                Ok(Some(Bone {
                    name,
                    parent: None,
                    direction: entry.direction.ok_or_else(|| missing("direction"))?,
                    length: entry.length.ok_or_else(|| missing("length"))?,
                    axis,
                    axis_inverse: axis.transpose(),
                    dofs: entry.dofs,
                }))
            })
            .collect::<Result<_>>()?;
        // Place bones parents first, following the hierarchy from the root.
        let mut frontier = 0;
        while frontier < bones.len() {
            let parent_name = bones[frontier].name.clone();
            for (line, _, names) in children.iter().filter(|(_, parent, _)| *parent == parent_name) {
                for child in names {
                    let slot = pending
                        .iter()
                        .position(|b| b.as_ref().is_some_and(|b| &b.name == child))
                        .ok_or_else(|| {
                            if bones.iter().any(|b| &b.name == child) {
                                error(*line, format!("bone '{child}' has two parents"))
                            } else {
                                error(*line, format!("the hierarchy names bone '{child}', which :bonedata does not define"))
                            }
                        })?;
                    let mut bone = pending[slot].take().expect("found above");
                    bone.parent = Some(frontier);
                    bones.push(bone);
                }
            }
            frontier += 1;
        }
        if let Some((line, parent, _)) = children.iter().find(|(_, p, _)| !bones.iter().any(|b| &b.name == p)) {
            return Err(error(*line, format!("the hierarchy gives children to '{parent}', which is not a bone under the root")));
        }
        if let Some(orphan) = pending.into_iter().flatten().next() {
            return Err(error(last_line, format!("bone '{}' is not in the :hierarchy", orphan.name)));
        }
        Ok(Self {
            bones,
            metres_per_unit: 0.0254 / length_multiplier,
            radians_per_unit,
        })
    }

    /// Bone names, root first, parents before children: the landmarks a joint map names (each
    /// bone's end; the root's translation for "root").
    pub fn bone_names(&self) -> impl Iterator<Item = &str> {
        self.bones.iter().map(|b| b.name.as_str())
    }

    /// The index of a bone by name.
    pub(super) fn bone(&self, name: &str) -> Option<usize> {
        self.bones.iter().position(|b| b.name == name)
    }
}
