//! Tool properties as SetProp and GetProp name them: `Tool.PtMeasPar.Speed.Act(…)`.

use super::{CommandError, fail};
use crate::ippdme::error::ErrorCode;
use crate::ippdme::syntax::{Argument, Line};

/// `Tool` (the active tool) or `FoundTool` (the one FindTool found).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ToolRef {
    /// The active tool.
    Active,
    /// The tool FindTool found.
    Found,
}

/// A parameter block of a tool.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Block {
    /// `GoToPar`: Speed, Accel.
    GoTo,
    /// `PtMeasPar`: Speed, Accel, Approach, Search, Retract.
    PtMeas,
}

/// A parameter of a block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Param {
    /// Speed (mm/s).
    Speed,
    /// Acceleration (mm/s²).
    Accel,
    /// Approach distance (mm).
    Approach,
    /// Search distance past the nominal point (mm).
    Search,
    /// Retract distance after the contact (mm; negative: back to the approach point).
    Retract,
}

impl Param {
    /// The parameters of `block`, in the specification's order.
    #[must_use]
    pub fn of(block: Block) -> &'static [Param] {
        match block {
            Block::GoTo => &[Param::Speed, Param::Accel],
            Block::PtMeas => &[
                Param::Speed,
                Param::Accel,
                Param::Approach,
                Param::Search,
                Param::Retract,
            ],
        }
    }

    fn parse(block: Block, s: &str) -> Option<Self> {
        Self::of(block).iter().copied().find(|p| p.name() == s)
    }

    /// Its name on the wire.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Speed => "Speed",
            Self::Accel => "Accel",
            Self::Approach => "Approach",
            Self::Search => "Search",
            Self::Retract => "Retract",
        }
    }
}

/// Which value of a parameter (§6.3.6): the actual one is the only one a client may set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Field {
    /// `.Act`, also what the bare name means.
    Act,
    /// `.Min`.
    Min,
    /// `.Max`.
    Max,
    /// `.Def`: the default.
    Def,
}

impl Field {
    fn parse(s: &str) -> Option<Self> {
        match s {
            "Act" => Some(Self::Act),
            "Min" => Some(Self::Min),
            "Max" => Some(Self::Max),
            "Def" => Some(Self::Def),
            _ => None,
        }
    }
}

/// What a GetProp asks for; `written` is the name as the client wrote it (the answer repeats it).
#[derive(Debug, Clone, PartialEq)]
pub enum PropQuery {
    /// A parameter's value.
    Param {
        /// Whose.
        tool: ToolRef,
        /// Which block.
        block: Block,
        /// Which parameter.
        param: Param,
        /// Which value.
        field: Field,
        /// As written.
        written: String,
    },
    /// `Tool.Name()`.
    Name {
        /// Whose.
        tool: ToolRef,
        /// As written.
        written: String,
    },
}

/// One assignment of a SetProp.
#[derive(Debug, Clone, PartialEq)]
pub struct PropSet {
    /// Whose.
    pub tool: ToolRef,
    /// Which block.
    pub block: Block,
    /// Which parameter.
    pub param: Param,
    /// The value (mm, mm/s, mm/s²).
    pub value: f64,
}

/// A property's dotted path up to the parameter: `(tool, block, param)` and the parts left.
fn prop_path<'a>(
    m: &str,
    parts: &'a [&'a str],
) -> Result<(ToolRef, Block, Param, &'a [&'a str]), CommandError> {
    let tool = tool_ref(m, parts)?;
    let block = match parts.get(1) {
        Some(&"PtMeasPar") => Block::PtMeas,
        Some(&"GoToPar") => Block::GoTo,
        Some(p) => {
            return fail(
                ErrorCode::BadArgument,
                format!("{m}: `{p}` is not GoToPar or PtMeasPar"),
            );
        }
        None => {
            return fail(
                ErrorCode::IncorrectArguments,
                format!("{m}: `{}` names no parameter", parts[0]),
            );
        }
    };
    let Some(p) = parts.get(2) else {
        return fail(
            ErrorCode::IncorrectArguments,
            format!("{m}: `{}` names no parameter", parts.join(".")),
        );
    };
    let param = Param::parse(block, p).ok_or_else(|| CommandError {
        code: ErrorCode::BadArgument,
        detail: format!("{m}: `{p}` is not a parameter of {}", parts[1]),
    })?;
    Ok((tool, block, param, &parts[3..]))
}

fn tool_ref(m: &str, parts: &[&str]) -> Result<ToolRef, CommandError> {
    match parts[0] {
        "Tool" => Ok(ToolRef::Active),
        "FoundTool" => Ok(ToolRef::Found),
        p => fail(
            ErrorCode::BadArgument,
            format!("{m}: `{p}` is not Tool or FoundTool"),
        ),
    }
}

pub(super) fn set_prop(line: &Line) -> Result<Vec<PropSet>, CommandError> {
    let m = &line.name;
    if line.args.is_empty() {
        return fail(ErrorCode::IncorrectArguments, "SetProp: nothing to set");
    }
    line.args
        .iter()
        .map(|a| {
            let Argument::Property { name, args } = a else {
                return fail(
                    ErrorCode::IncorrectArguments,
                    format!("{m}: `{a}` is not a property"),
                );
            };
            let parts: Vec<&str> = name.split('.').collect();
            let (tool, block, param, rest) = prop_path(m, &parts)?;
            match rest {
                [] | ["Act"] => {}
                [f, ..] if Field::parse(f).is_some() => {
                    return fail(
                        ErrorCode::BadArgument,
                        format!("{m}: only the Act value can be set, not {f}"),
                    );
                }
                [f, ..] => return fail(ErrorCode::BadArgument, format!("{m}: `{f}` is not Act")),
            }
            if rest.len() > 1 {
                return fail(
                    ErrorCode::BadArgument,
                    format!("{m}: `{name}` has too many parts"),
                );
            }
            match args.as_slice() {
                [v] => Ok(PropSet {
                    tool,
                    block,
                    param,
                    value: *v,
                }),
                [] if rest == ["Act"] => {
                    fail(ErrorCode::BadArgument, format!("{m}: {name}() needs a number"))
                }
                _ => fail(
                    ErrorCode::IncorrectArguments,
                    format!("{m}: {name}() takes one number"),
                ),
            }
        })
        .collect()
}

/// Tool properties of the specification this server does not give.
const OTHER_TOOL_PROPERTIES: &[&str] = &[
    "Id",
    "CollisionVolume",
    "Alignment",
    "AvrRadius",
    "AlignmentVolume",
    "ScanPar",
    "A",
    "B",
    "C",
];

pub(super) fn get_prop(line: &Line) -> Result<Vec<PropQuery>, CommandError> {
    let m = &line.name;
    if line.args.is_empty() {
        return fail(ErrorCode::IncorrectArguments, format!("{m}: nothing to get"));
    }
    line.args
        .iter()
        .map(|a| {
            let Argument::Property { name, args } = a else {
                return fail(
                    ErrorCode::IncorrectArguments,
                    format!("{m}: `{a}` is not a property"),
                );
            };
            if !args.is_empty() {
                return fail(
                    ErrorCode::IncorrectArguments,
                    format!("{m}: {name}() takes no numbers"),
                );
            }
            let parts: Vec<&str> = name.split('.').collect();
            let tool = tool_ref(m, &parts)?;
            match parts.get(1) {
                Some(&"Name") if parts.len() == 2 => {
                    return Ok(PropQuery::Name {
                        tool,
                        written: name.clone(),
                    });
                }
                Some(p) if OTHER_TOOL_PROPERTIES.contains(p) => {
                    return fail(
                        ErrorCode::ArgumentNotSupported,
                        format!("{m}: this server has no {p}"),
                    );
                }
                _ => {}
            }
            let (tool, block, param, rest) = prop_path(m, &parts)?;
            let field = match rest {
                [] => Field::Act,
                [f] => Field::parse(f).ok_or_else(|| CommandError {
                    code: ErrorCode::BadArgument,
                    detail: format!("{m}: `{f}` is not Act, Min, Max or Def"),
                })?,
                _ => {
                    return fail(
                        ErrorCode::BadArgument,
                        format!("{m}: `{name}` has too many parts"),
                    );
                }
            };
            Ok(PropQuery::Param {
                tool,
                block,
                param,
                field,
                written: name.clone(),
            })
        })
        .collect()
}
