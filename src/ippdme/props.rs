//! The tool properties a client sets and reads: the actual values of Tool.PtMeasPar.{Speed,
//! Accel, Approach, Search, Retract} and Tool.GoToPar.{Speed, Accel}, kept inside the tool's
//! ranges (§6.3.6, §6.3.7). SI inside; the wire's mm, mm/s and mm/s² are all ×1000.

use super::command::{Block, Field, Param};
use super::machine::{Motion, Probing, Range, ToolInfo, ToolLimits};

/// Wire units (mm, mm/s, mm/s²) per SI unit (m, m/s, m/s²).
pub const WIRE_PER_SI: f64 = 1e3;

/// The range of a parameter.
#[must_use]
pub fn range(limits: &ToolLimits, block: Block, param: Param) -> Option<Range> {
    Some(match (block, param) {
        (Block::GoTo, Param::Speed) => limits.goto_speed,
        (Block::GoTo, Param::Accel) => limits.goto_accel,
        (Block::PtMeas, Param::Speed) => limits.probing_speed,
        (Block::PtMeas, Param::Accel) => limits.probing_accel,
        (Block::PtMeas, Param::Approach) => limits.approach,
        (Block::PtMeas, Param::Search) => limits.search,
        (Block::PtMeas, Param::Retract) => limits.retract,
        (Block::GoTo, _) => return None,
    })
}

/// The actual parameter values of one tool (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct ToolParams {
    limits: ToolLimits,
    act: Vec<((Block, Param), f64)>,
}

/// A value that had to be clamped into its range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clamped {
    /// The value asked for (SI).
    pub asked: f64,
    /// The value set (SI).
    pub set: f64,
}

impl ToolParams {
    /// The defaults of `tool`.
    #[must_use]
    pub fn new(tool: &ToolInfo) -> Self {
        let mut p = Self {
            limits: tool.limits,
            act: Vec::new(),
        };
        p.reset();
        p
    }

    /// Every actual value back to its default (a tool change, §6.3.6).
    pub fn reset(&mut self) {
        self.act = [Block::GoTo, Block::PtMeas]
            .into_iter()
            .flat_map(|b| Param::of(b).iter().map(move |p| (b, *p)))
            .filter_map(|(b, p)| range(&self.limits, b, p).map(|r| ((b, p), r.default)))
            .collect();
    }

    /// A value of a parameter (SI).
    #[must_use]
    pub fn get(&self, block: Block, param: Param, field: Field) -> f64 {
        let r = range(&self.limits, block, param).expect("typed commands name existing parameters");
        match field {
            Field::Act => self.act(block, param),
            Field::Min => r.min,
            Field::Max => r.max,
            Field::Def => r.default,
        }
    }

    fn act(&self, block: Block, param: Param) -> f64 {
        self.act
            .iter()
            .find(|(k, _)| *k == (block, param))
            .map(|(_, v)| *v)
            .expect("every parameter has a value")
    }

    /// Set the actual value (SI), clamped into the range (§6.3.6: the client's value above
    /// the maximum sets the maximum, and a warning 0504 follows).
    pub fn set(&mut self, block: Block, param: Param, value: f64) -> Result<(), Clamped> {
        let r = range(&self.limits, block, param).expect("typed commands name existing parameters");
        let (v, clamped) = r.clamp(value);
        for (k, a) in &mut self.act {
            if *k == (block, param) {
                *a = v;
            }
        }
        if clamped {
            Err(Clamped { asked: value, set: v })
        } else {
            Ok(())
        }
    }

    /// The GoTo motion.
    #[must_use]
    pub fn goto(&self) -> Motion {
        Motion {
            speed: self.act(Block::GoTo, Param::Speed),
            accel: self.act(Block::GoTo, Param::Accel),
        }
    }

    /// What a PtMeas uses.
    #[must_use]
    pub fn probing(&self) -> Probing {
        Probing {
            approach: self.act(Block::PtMeas, Param::Approach),
            search: self.act(Block::PtMeas, Param::Search),
            retract: self.act(Block::PtMeas, Param::Retract),
            probing: Motion {
                speed: self.act(Block::PtMeas, Param::Speed),
                accel: self.act(Block::PtMeas, Param::Accel),
            },
            positioning: self.goto(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(min: f64, max: f64, default: f64) -> Range {
        Range { min, max, default }
    }

    fn tool() -> ToolInfo {
        ToolInfo {
            name: "T".into(),
            ball_radius: 1e-3,
            limits: ToolLimits {
                goto_speed: r(0.001, 0.05, 0.02),
                goto_accel: r(0.01, 0.5, 0.2),
                probing_speed: r(1e-4, 0.05, 0.005),
                probing_accel: r(0.01, 0.5, 0.5),
                approach: r(1e-5, 0.05, 0.003),
                search: r(1e-5, 0.05, 0.002),
                retract: r(-1e-3, 0.05, 0.001),
            },
        }
    }

    #[test]
    fn values_stay_in_range_and_reset_to_defaults() {
        let mut p = ToolParams::new(&tool());
        assert_eq!(p.get(Block::PtMeas, Param::Approach, Field::Act), 0.003);
        assert_eq!(p.get(Block::PtMeas, Param::Approach, Field::Max), 0.05);
        assert_eq!(p.set(Block::PtMeas, Param::Speed, 0.01), Ok(()));
        assert_eq!(p.probing().probing.speed, 0.01);
        assert_eq!(
            p.set(Block::GoTo, Param::Speed, 1.0),
            Err(Clamped {
                asked: 1.0,
                set: 0.05
            })
        );
        assert_eq!(p.goto().speed, 0.05);
        assert_eq!(p.probing().positioning.speed, 0.05);
        assert_eq!(p.set(Block::PtMeas, Param::Retract, -0.1).unwrap_err().set, -1e-3);
        p.reset();
        assert_eq!(p.goto().speed, 0.02);
        assert_eq!(p.get(Block::PtMeas, Param::Retract, Field::Act), 0.001);
        assert!(range(&tool().limits, Block::GoTo, Param::Search).is_none());
    }
}
