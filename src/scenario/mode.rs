//! Where the touches come from: the one mode enum of the scenario's `mode`, the sweep's `mode`
//! axis and the CLI's `--mode`.

use serde::{Deserialize, Serialize};

/// Where the touches come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The paper's analytic simulation: inverse kinematics of the true machine plus encoder
    /// noise (in a sweep, with the flank offsets of the backlash decided by the true machine's
    /// statics).
    #[default]
    Analytic,
    /// The physics twin's probing cycle: the twin built to `[machine.true]`, its probe, the
    /// `[twin]` imperfections (in a sweep, the grid point's backlash, friction and clearance).
    Physics,
}

impl Mode {
    /// Every mode, in the order of the names in messages.
    pub const ALL: [Self; 2] = [Self::Analytic, Self::Physics];

    /// Name as written in scenario files and outputs.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Analytic => "analytic",
            Self::Physics => "physics",
        }
    }

    /// The mode named `name` as written, if any.
    #[must_use]
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::Mode;

    #[test]
    fn names_round_trip_and_match_serde() {
        for m in Mode::ALL {
            assert_eq!(Mode::parse(m.name()), Some(m));
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(json, format!("\"{}\"", m.name()));
        }
        assert_eq!(Mode::parse("Physics"), None);
    }
}
