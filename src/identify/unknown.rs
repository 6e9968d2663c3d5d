use std::fmt;
use std::str::FromStr;

use thiserror::Error;

/// One parameter that identification may estimate. Sphere indices are 0-based inside; their
/// names are 1-based (`sphere1.x` is `SphereX(0)`), as in the scenario files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Unknown {
    /// Virtual rod length `l_i` (m).
    Rod(usize),
    /// Carriage zero-offset error `Δq_i` (m).
    Dq(usize),
    /// Probe length `l_p` (m).
    Probe,
    /// x of sphere `k`'s centre (m).
    SphereX(usize),
    /// y of sphere `k`'s centre (m).
    SphereY(usize),
    /// z of sphere `k`'s centre (m).
    SphereZ(usize),
    /// Effective radius `R` = sphere radius + probe-ball radius (m) of sphere `k`, shared by
    /// every sphere the problem touches (they must all have the same radius: [`crate::identify::solve`]
    /// checks it). Named `R`; parsed as `Radius(0)`, which a scenario resolves to its case's
    /// first sphere.
    Radius(usize),
    /// Ball-screw backlash width `b_i` of axis `i` (m): enters as `±b_i/2` on `q_i`, with the
    /// sign of the flank each carriage bears on (see [`super::Backlash`]).
    Backlash(usize),
}

/// A name that is not an unknown.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error(
    "unknown parameter name `{0}`: expected one of l0 l1 l2 dq0 dq1 dq2 lp R b0 b1 b2 sphere<k>.x sphere<k>.y sphere<k>.z (k from 1)"
)]
pub struct ParseUnknownError(pub String);

impl FromStr for Unknown {
    type Err = ParseUnknownError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = || ParseUnknownError(s.to_string());
        Ok(match s {
            "l0" => Self::Rod(0),
            "l1" => Self::Rod(1),
            "l2" => Self::Rod(2),
            "dq0" => Self::Dq(0),
            "dq1" => Self::Dq(1),
            "dq2" => Self::Dq(2),
            "lp" => Self::Probe,
            "R" => Self::Radius(0),
            "b0" => Self::Backlash(0),
            "b1" => Self::Backlash(1),
            "b2" => Self::Backlash(2),
            _ => {
                let rest = s.strip_prefix("sphere").ok_or_else(err)?;
                let (k, axis) = rest.split_once('.').ok_or_else(err)?;
                let k: usize = k.parse().map_err(|_| err())?;
                if k == 0 || k.to_string() != rest[..rest.len() - axis.len() - 1] {
                    return Err(err());
                }
                match axis {
                    "x" => Self::SphereX(k - 1),
                    "y" => Self::SphereY(k - 1),
                    "z" => Self::SphereZ(k - 1),
                    _ => return Err(err()),
                }
            }
        })
    }
}

impl fmt::Display for Unknown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Rod(i) => write!(f, "l{i}"),
            Self::Dq(i) => write!(f, "dq{i}"),
            Self::Probe => write!(f, "lp"),
            Self::SphereX(k) => write!(f, "sphere{}.x", k + 1),
            Self::SphereY(k) => write!(f, "sphere{}.y", k + 1),
            Self::SphereZ(k) => write!(f, "sphere{}.z", k + 1),
            Self::Radius(_) => write!(f, "R"),
            Self::Backlash(i) => write!(f, "b{i}"),
        }
    }
}

impl Unknown {
    /// The sphere this unknown belongs to, if any (0-based).
    #[must_use]
    pub fn sphere(&self) -> Option<usize> {
        match self {
            Self::SphereX(k) | Self::SphereY(k) | Self::SphereZ(k) => Some(*k),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for u in [
            Unknown::Rod(2),
            Unknown::Dq(0),
            Unknown::Probe,
            Unknown::SphereX(0),
            Unknown::SphereY(3),
            Unknown::SphereZ(11),
            Unknown::Radius(0),
            Unknown::Backlash(1),
        ] {
            assert_eq!(u.to_string().parse::<Unknown>().unwrap(), u);
        }
        for bad in [
            "l3",
            "sphere0.x",
            "sphere1.w",
            "sphere01.x",
            "sphere.x",
            "r",
            "dq",
            "b3",
        ] {
            assert!(bad.parse::<Unknown>().is_err(), "{bad}");
        }
    }
}
