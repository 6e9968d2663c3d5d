//! Fit methods of a sweep: the paper's model, or backlash-aware with a flank model.

use serde::{Deserialize, Serialize};

use crate::mechanics::FlankModel;

/// How a case's unknowns are fitted: as written (the paper's model), or with the backlash
/// widths `b0 b1 b2` added and the flank of every touch from a [`FlankModel`]. Written (in
/// `[sweep] flank_models`, the records and the outputs) as its [name](Self::name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// The case's unknowns, no backlash term.
    Paper,
    /// The case's unknowns plus `b0 b1 b2`, flanks from the model.
    Aware(FlankModel),
}

impl Method {
    /// Name as written in `[sweep] flank_models` and in the outputs.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "none",
            Self::Aware(m) => m.name(),
        }
    }

    /// The method named `s` as written, if any.
    #[must_use]
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "none" => Self::Paper,
            "direction" => Self::Aware(FlankModel::Direction),
            "load" => Self::Aware(FlankModel::Load),
            "truth" => Self::Aware(FlankModel::Truth),
            _ => return None,
        })
    }
}

impl Serialize for Method {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Method {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Self::parse(&name).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "unknown fit method \"{name}\": expected \"none\", \"direction\", \"load\" or \"truth\""
            ))
        })
    }
}
