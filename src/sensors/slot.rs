//! The five places a device can be worn, in Ego4o/IMUPoser order.

use crate::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Slot {
    LeftWrist,
    RightWrist,
    LeftHip,
    RightHip,
    Head,
}

impl Slot {
    pub const ALL: [Slot; 5] = [Slot::LeftWrist, Slot::RightWrist, Slot::LeftHip, Slot::RightHip, Slot::Head];

    /// The protocol's short name: LW, RW, LP, RP, H.
    pub fn code(self) -> &'static str {
        match self {
            Slot::LeftWrist => "LW",
            Slot::RightWrist => "RW",
            Slot::LeftHip => "LP",
            Slot::RightHip => "RP",
            Slot::Head => "H",
        }
    }

    pub fn from_code(code: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|s| s.code() == code)
            .ok_or_else(|| Error::Shape(format!("unknown sensor slot '{code}' (known: LW, RW, LP, RP, H)")))
    }

    pub fn index(self) -> usize {
        self as usize
    }

    /// The joint whose motion the device's acceleration follows (with joints only, the device is
    /// taken to sit on the joint, as the paper does).
    pub fn joint(self) -> usize {
        match self {
            Slot::LeftWrist => 20,
            Slot::RightWrist => 21,
            Slot::LeftHip => 1,
            Slot::RightHip => 2,
            Slot::Head => 15,
        }
    }

    /// The bone (parent, child) whose orientation the device reports: forearm, thigh, neck-head.
    pub fn bone(self) -> (usize, usize) {
        match self {
            Slot::LeftWrist => (18, 20),
            Slot::RightWrist => (19, 21),
            Slot::LeftHip => (1, 4),
            Slot::RightHip => (2, 5),
            Slot::Head => (12, 15),
        }
    }
}

/// One value for each of the five slots, indexed by [`Slot`]: signals, formats, sample buffers,
/// calibrations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PerSlot<T>([T; 5]);

impl<T> PerSlot<T> {
    /// The value `make` gives each slot.
    pub fn from_fn(mut make: impl FnMut(Slot) -> T) -> Self {
        Self(Slot::ALL.map(&mut make))
    }

    /// Every slot's value, with its slot, in [`Slot::ALL`] order.
    pub fn iter(&self) -> impl Iterator<Item = (Slot, &T)> {
        Slot::ALL.into_iter().zip(&self.0)
    }

    pub fn values(&self) -> impl Iterator<Item = &T> {
        self.0.iter()
    }

    pub fn values_mut(&mut self) -> impl Iterator<Item = &mut T> {
        self.0.iter_mut()
    }
}

impl<T: Clone> PerSlot<T> {
    pub fn filled(value: T) -> Self {
        Self::from_fn(|_| value.clone())
    }
}

impl<T> std::ops::Index<Slot> for PerSlot<T> {
    type Output = T;
    fn index(&self, slot: Slot) -> &T {
        &self.0[slot.index()]
    }
}

impl<T> std::ops::IndexMut<Slot> for PerSlot<T> {
    fn index_mut(&mut self, slot: Slot) -> &mut T {
        &mut self.0[slot.index()]
    }
}

/// Parses a configuration such as `LW+RP+H` into its slots.
pub fn parse_configuration(name: &str) -> Result<Vec<Slot>> {
    let slots: Vec<Slot> = name.split('+').map(Slot::from_code).collect::<Result<_>>()?;
    if let Some(twice) = slots.iter().enumerate().find(|(i, s)| slots[..*i].contains(s)) {
        return Err(Error::Shape(format!("'{name}' lists slot {} twice", twice.1.code())));
    }
    if slots.is_empty() || slots.len() > 3 {
        return Err(Error::Shape(format!("'{name}' has {} slots; 1 to 3 are supported", slots.len())));
    }
    Ok(slots)
}

/// The inverse of [`parse_configuration`]: the slots' codes joined by `+`.
pub fn configuration_name(slots: &[Slot]) -> String {
    slots.iter().map(|s| s.code()).collect::<Vec<_>>().join("+")
}

/// The 24 configurations of the paper's supplementary tables, in its order.
pub const CONFIGURATIONS: [&str; 24] = [
    "H", "LP", "RP", "LW", "RW", "LP+H", "LP+RP", "LW+H", "LW+LP", "LW+RP", "LW+RW", "RP+H", "RW+H",
    "RW+LP", "RW+RP", "LW+LP+H", "LW+LP+RP", "LW+RP+H", "LW+RW+H", "LW+RW+LP", "LW+RW+RP",
    "RW+LP+H", "RW+LP+RP", "RW+RP+H",
];
