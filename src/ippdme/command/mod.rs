//! Typed commands: a [`Line`]'s method and arguments checked against what each method takes
//! (§6.3), or the error the command gets. Pure. Lengths stay in mm and times in s, as on the
//! wire; the session converts them.
//!
//! The error codes follow NIST's command parser (the I++ DME test suite) where it has one:
//! 0502 for a wrong form (count, kind of argument, a repeated one), 0509 for a wrong value or a
//! part of a property name the method does not know, 0507 for a name the specification does not
//! define, 0001 for an event method without an event tag and the reverse. A method of the
//! specification this server does not implement is 0501; an argument of another machine class
//! (a rotary table's `R()`, a head's `Tool.A()`) is 0506.

mod items;
mod property;

pub use items::{Item, Target};
pub use property::{Block, Field, Param, PropQuery, PropSet, ToolRef};

use super::error::ErrorCode;
use super::syntax::{Argument, Line, Tag};
use items::{Allowed, go_to, items, on_move_report, pt_meas};
use property::{get_prop, set_prop};

/// Methods of the specification (1.4.3) that this server does not implement: answered 0501.
pub const UNSUPPORTED: &[&str] = &[
    "AlignPart",
    "AlignTool",
    "CenterPart",
    "EnumAllProp",
    "EnumProp",
    "FoundTool",
    "GetCoordSystem",
    "GetCsyTransformation",
    "GetErrorInfo",
    "GoToPar",
    "LockAxis",
    "LockPosition",
    "OnScanReport",
    "PtMeasPar",
    "ReQualify",
    "ScanInCylEndIsPlane",
    "ScanInCylEndIsSphere",
    "ScanInPlaneEndIsCyl",
    "ScanInPlaneEndIsPlane",
    "ScanInPlaneEndIsSphere",
    "ScanOnCircle",
    "ScanOnCircleHint",
    "ScanOnCurve",
    "ScanOnCurveDensity",
    "ScanOnCurveHint",
    "ScanOnLine",
    "ScanOnLineHint",
    "ScanUnknownDensity",
    "ScanUnknownHint",
    "SetCoordSystem",
    "SetCsyTransformation",
    "SetTool",
    "TiltCenterPart",
    "TiltPart",
    "Tool",
];

/// The methods this server implements.
pub const SUPPORTED: &[&str] = &[
    "AbortE",
    "ChangeTool",
    "ClearAllErrors",
    "DisableUser",
    "EnableUser",
    "EndSession",
    "EnumTools",
    "FindTool",
    "Get",
    "GetChangeToolAction",
    "GetDMEVersion",
    "GetErrStatusE",
    "GetMachineClass",
    "GetProp",
    "GetPropE",
    "GetXtdErrStatus",
    "GoTo",
    "Home",
    "IsHomed",
    "IsUserEnabled",
    "OnMoveReportE",
    "OnPtMeasReport",
    "PtMeas",
    "SetProp",
    "StartSession",
    "StopAllDaemons",
    "StopDaemon",
];

/// The methods of the fast queue: they need an event tag and bypass the queue (§6.2.1).
pub const EVENT_METHODS: &[&str] = &["AbortE", "GetErrStatusE", "GetPropE", "OnMoveReportE"];

/// A command with typed arguments.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Start a session.
    StartSession,
    /// End it.
    EndSession,
    /// `DMEVersion("1.4")`.
    GetDmeVersion,
    /// `GetMachineClass(CartCMM)`.
    GetMachineClass,
    /// Home the machine.
    Home,
    /// `IsHomed(0|1)`.
    IsHomed,
    /// Let the user move the machine (there is no jog box: only a flag).
    EnableUser,
    /// The reverse.
    DisableUser,
    /// `IsUserEnabled(0|1)`.
    IsUserEnabled,
    /// `ErrStatus(0|1)`, at once.
    GetErrStatusE,
    /// Status lines.
    GetXtdErrStatus,
    /// Leave the error state.
    ClearAllErrors,
    /// The tools' names.
    EnumTools,
    /// Point FoundTool at a tool.
    FindTool(String),
    /// Make a tool the active one.
    ChangeTool(String),
    /// How a tool change would be made.
    GetChangeToolAction(String),
    /// Set parameters.
    SetProp(Vec<PropSet>),
    /// Read properties (`fast`: GetPropE, at once).
    GetProp {
        /// The properties.
        queries: Vec<PropQuery>,
        /// GetPropE.
        fast: bool,
    },
    /// The present position.
    Get(Vec<Item>),
    /// Move the tip.
    GoTo(Target),
    /// Measure one point.
    PtMeas {
        /// The nominal point (mm).
        target: Target,
        /// The direction away from the material (normalised), or `None`.
        ijk: Option<[f64; 3]>,
    },
    /// The format of the PtMeas reports.
    OnPtMeasReport(Vec<Item>),
    /// Start the move-report daemon.
    OnMoveReportE {
        /// Report after this time (s) …
        time: Option<f64>,
        /// … or this distance (mm).
        dis: Option<f64>,
        /// What to report.
        items: Vec<Item>,
    },
    /// Stop the daemon of an event tag.
    StopDaemon(u16),
    /// Stop every daemon.
    StopAllDaemons,
    /// Abort what runs and what waits.
    AbortE,
}

/// Why a line's method cannot run: the code and, for people, what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CommandError {
    /// The error to answer.
    pub code: ErrorCode,
    /// What is wrong.
    pub detail: String,
}

pub(super) fn fail<T>(code: ErrorCode, detail: impl Into<String>) -> Result<T, CommandError> {
    Err(CommandError {
        code,
        detail: detail.into(),
    })
}

fn no_args(line: &Line, c: Command) -> Result<Command, CommandError> {
    if line.args.is_empty() {
        Ok(c)
    } else {
        fail(
            ErrorCode::IncorrectArguments,
            format!("{} takes no arguments", line.name),
        )
    }
}

fn one_string(line: &Line) -> Result<String, CommandError> {
    match line.args.as_slice() {
        [Argument::Str(s)] => Ok(s.clone()),
        [_] => fail(
            ErrorCode::BadArgument,
            format!("{}: the argument must be a string", line.name),
        ),
        _ => fail(
            ErrorCode::IncorrectArguments,
            format!("{} takes one string", line.name),
        ),
    }
}

/// Whether a method belongs to the fast queue.
#[must_use]
pub fn is_event_method(name: &str) -> bool {
    EVENT_METHODS.contains(&name)
}

/// Type a line's method and arguments.
pub fn type_command(line: &Line) -> Result<Command, CommandError> {
    let name = line.name.as_str();
    let known = SUPPORTED.contains(&name) || UNSUPPORTED.contains(&name);
    if !known {
        return if name.contains('.') {
            fail(
                ErrorCode::UnsupportedCommand,
                format!("{name}: no vendor extension is supported"),
            )
        } else {
            fail(
                ErrorCode::IllegalCommand,
                format!("{name} is not a method of I++ DME 1.4"),
            )
        };
    }
    match (line.tag, is_event_method(name)) {
        (Tag::Command(_), true) => {
            return fail(
                ErrorCode::IllegalTag,
                format!("{name} needs an event tag (E0001-E9999)"),
            );
        }
        (Tag::Event(_), false) => {
            return fail(
                ErrorCode::IllegalTag,
                format!("{name} is not an event method: it needs a command tag"),
            );
        }
        _ => {}
    }
    if UNSUPPORTED.contains(&name) {
        return fail(
            ErrorCode::UnsupportedCommand,
            format!("{name} is not implemented by this server"),
        );
    }
    Ok(match name {
        "StartSession" => no_args(line, Command::StartSession)?,
        "EndSession" => no_args(line, Command::EndSession)?,
        "GetDMEVersion" => no_args(line, Command::GetDmeVersion)?,
        "GetMachineClass" => no_args(line, Command::GetMachineClass)?,
        "Home" => no_args(line, Command::Home)?,
        "IsHomed" => no_args(line, Command::IsHomed)?,
        "EnableUser" => no_args(line, Command::EnableUser)?,
        "DisableUser" => no_args(line, Command::DisableUser)?,
        "IsUserEnabled" => no_args(line, Command::IsUserEnabled)?,
        "GetErrStatusE" => no_args(line, Command::GetErrStatusE)?,
        "GetXtdErrStatus" => no_args(line, Command::GetXtdErrStatus)?,
        "ClearAllErrors" => no_args(line, Command::ClearAllErrors)?,
        "EnumTools" => no_args(line, Command::EnumTools)?,
        "StopAllDaemons" => no_args(line, Command::StopAllDaemons)?,
        "AbortE" => no_args(line, Command::AbortE)?,
        "FindTool" => Command::FindTool(one_string(line)?),
        "ChangeTool" => Command::ChangeTool(one_string(line)?),
        "GetChangeToolAction" => Command::GetChangeToolAction(one_string(line)?),
        "StopDaemon" => match line.args.as_slice() {
            [Argument::ETag(n)] => Command::StopDaemon(*n),
            [_] => {
                return fail(
                    ErrorCode::BadArgument,
                    "StopDaemon: the argument must be an event tag",
                );
            }
            _ => return fail(ErrorCode::IncorrectArguments, "StopDaemon takes one event tag"),
        },
        "Get" => Command::Get(items(line, Allowed::Get)?),
        "OnPtMeasReport" => Command::OnPtMeasReport(items(line, Allowed::PtMeasReport)?),
        "OnMoveReportE" => on_move_report(line)?,
        "GoTo" => Command::GoTo(go_to(line)?),
        "PtMeas" => pt_meas(line)?,
        "SetProp" => Command::SetProp(set_prop(line)?),
        "GetProp" | "GetPropE" => Command::GetProp {
            queries: get_prop(line)?,
            fast: name == "GetPropE",
        },
        _ => unreachable!("every supported method is typed: {name}"),
    })
}
