//! The validation sets of a run (`--val bandai:val,hdm05:val`): each scored on its own, and
//! checkpoints and settings chosen on their equally weighted mean, so a small
//! out-of-distribution set counts as much as a large in-distribution one.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::data::dataset::WindowSet;
use ego4o::Result;

/// One validation point: each set's MPJPE (mm) at a step.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct ValidationPoint {
    pub step: usize,
    pub by_set: BTreeMap<String, f64>,
}

impl ValidationPoint {
    /// The equally weighted mean over the sets.
    pub fn mean(&self) -> f64 {
        self.by_set.values().sum::<f64>() / self.by_set.len().max(1) as f64
    }

    /// For the logs: `mean (bandai:val a, hdm05:val b)`.
    pub fn describe(&self) -> String {
        let sets: Vec<String> = self.by_set.iter().map(|(name, mm)| format!("{name} {mm:.1}")).collect();
        format!("{:.1} mm ({})", self.mean(), sets.join(", "))
    }
}

/// Scores `score` on each named set.
pub fn validate<T>(step: usize, sets: &[(String, T)], score: impl Fn(&T) -> Result<f64>) -> Result<ValidationPoint> {
    let by_set = sets.iter().map(|(name, set)| Ok((name.clone(), score(set)?))).collect::<Result<_>>()?;
    Ok(ValidationPoint { step, by_set })
}

/// Named window sets, one per validation part.
pub type ValidationSets = Vec<(String, WindowSet)>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mean_weighs_every_set_equally() {
        let sets = vec![("a".to_string(), 10.0), ("b".to_string(), 30.0)];
        let point = validate(5, &sets, |mm| Ok(*mm)).unwrap();
        assert_eq!(point.mean(), 20.0);
        assert_eq!(point.describe(), "20.0 mm (a 10.0, b 30.0)");
    }
}
