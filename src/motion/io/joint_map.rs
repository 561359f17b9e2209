//! Maps from a source skeleton's landmarks onto the 22 SMPL joints: which joint (or midpoint of
//! two) of a BVH hierarchy, or which bone end of an ASF skeleton, each SMPL joint is.

use crate::motion::skeleton::JOINT_COUNT;
use crate::{Error, Result};

/// Where an SMPL-22 joint comes from in a source skeleton.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum JointSource {
    Joint(&'static str),
    /// Halfway between two source joints (Bandai has no joint for spine2).
    Midpoint(&'static str, &'static str),
}

/// A map from a source skeleton's joint names onto the 22 SMPL joints, in SMPL order.
#[derive(Clone, Debug)]
pub struct JointMap {
    pub name: &'static str,
    pub sources: [JointSource; JOINT_COUNT],
}

impl JointMap {
    /// Bandai-Namco Research Motiondataset 1 and 2 (BVH).
    pub fn bandai() -> Self {
        use JointSource::{Joint, Midpoint};
        Self {
            name: "bandai",
            sources: [
                Joint("Hips"),
                Joint("UpperLeg_L"),
                Joint("UpperLeg_R"),
                Joint("Spine"),
                Joint("LowerLeg_L"),
                Joint("LowerLeg_R"),
                Midpoint("Spine", "Chest"),
                Joint("Foot_L"),
                Joint("Foot_R"),
                Joint("Chest"),
                Joint("Toes_L"),
                Joint("Toes_R"),
                Joint("Neck"),
                Joint("Shoulder_L"),
                Joint("Shoulder_R"),
                Joint("Head"),
                Joint("UpperArm_L"),
                Joint("UpperArm_R"),
                Joint("LowerArm_L"),
                Joint("LowerArm_R"),
                Joint("Hand_L"),
                Joint("Hand_R"),
            ],
        }
    }

    /// The CMU motion capture database's BVH conversion (Hips, LowerBack, Spine, Spine1, ...).
    pub fn cmu() -> Self {
        use JointSource::Joint;
        Self {
            name: "cmu",
            sources: [
                Joint("Hips"),
                Joint("LeftUpLeg"),
                Joint("RightUpLeg"),
                Joint("LowerBack"),
                Joint("LeftLeg"),
                Joint("RightLeg"),
                Joint("Spine"),
                Joint("LeftFoot"),
                Joint("RightFoot"),
                Joint("Spine1"),
                Joint("LeftToeBase"),
                Joint("RightToeBase"),
                Joint("Neck"),
                Joint("LeftShoulder"),
                Joint("RightShoulder"),
                Joint("Head"),
                Joint("LeftArm"),
                Joint("RightArm"),
                Joint("LeftForeArm"),
                Joint("RightForeArm"),
                Joint("LeftHand"),
                Joint("RightHand"),
            ],
        }
    }

    /// CMU-style ASF skeletons (the CMU database, HDM05), chosen so the proportions match the
    /// Bandai map the models learned from. Each name is a bone's end: the hip is where
    /// `lhipjoint` ends, the knee the femur's end, the ankle the tibia's, the foot (SMPL's ball of
    /// the foot) the foot bone's. The spine ends `lowerback` (spine1), halfway up `upperback`
    /// (spine2) and at its end (spine3, below the clavicles' origin); the neck ends `lowerneck`
    /// and the head `upperneck` (the skull's base, where Bandai's Head joint sits). The collar is
    /// halfway along the clavicle, the shoulder its end, the elbow the humerus's end, and the
    /// wrist the end of `lwrist` (the forearm's twist segment after `lradius`).
    pub fn acclaim() -> Self {
        use JointSource::{Joint, Midpoint};
        Self {
            name: "acclaim",
            sources: [
                Joint("root"),
                Joint("lhipjoint"),
                Joint("rhipjoint"),
                Joint("lowerback"),
                Joint("lfemur"),
                Joint("rfemur"),
                Midpoint("lowerback", "upperback"),
                Joint("ltibia"),
                Joint("rtibia"),
                Joint("upperback"),
                Joint("lfoot"),
                Joint("rfoot"),
                Joint("lowerneck"),
                Midpoint("thorax", "lclavicle"),
                Midpoint("thorax", "rclavicle"),
                Joint("upperneck"),
                Joint("lclavicle"),
                Joint("rclavicle"),
                Joint("lhumerus"),
                Joint("rhumerus"),
                Joint("lwrist"),
                Joint("rwrist"),
            ],
        }
    }

    /// The first of `maps` whose joints all exist among `names`.
    pub fn detect(maps: &[Self], names: &[&str]) -> Result<Self> {
        maps.iter().find(|map| map.resolve(names).is_ok()).cloned().ok_or_else(|| {
            let tried: Vec<_> = maps.iter().map(|m| m.name).collect();
            Error::JointMap(format!(
                "no built-in joint map ({}) fits the joints [{}]",
                tried.join(", "),
                names.join(", ")
            ))
        })
    }

    /// For each SMPL joint, the indices in `names` of the two source joints to average (the
    /// same index twice for a single joint).
    pub fn resolve(&self, names: &[&str]) -> Result<Vec<(usize, usize)>> {
        let find = |name: &str| {
            names.iter().position(|n| *n == name).ok_or_else(|| {
                Error::JointMap(format!("the '{}' map needs joint '{name}', absent here", self.name))
            })
        };
        self.sources
            .iter()
            .map(|source| match source {
                JointSource::Joint(name) => find(name).map(|i| (i, i)),
                JointSource::Midpoint(a, b) => Ok((find(a)?, find(b)?)),
            })
            .collect()
    }
}
