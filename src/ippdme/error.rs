//! The errors of the protocol as the specification lists them (I++ DME 1.4.3, §8.2): number,
//! default severity and text. Only the codes the server sends are here; docs/ippdme.md says
//! when each is sent.

/// Severity class of an error (the `F1` field of `Error(F1,F2,"F3","text")`, §8.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// 0: information.
    Info,
    /// 1: warning; does not interfere with pending commands.
    Warning,
    /// 2: error the client can repair; needs ClearAllErrors.
    Error,
    /// 3: error that needs the user; needs ClearAllErrors.
    UserError,
    /// 9: fatal server error.
    Fatal,
}

impl Severity {
    /// The digit on the wire.
    #[must_use]
    pub fn digit(self) -> u8 {
        match self {
            Self::Info => 0,
            Self::Warning => 1,
            Self::Error => 2,
            Self::UserError => 3,
            Self::Fatal => 9,
        }
    }

    /// Whether the error puts the server into its error state (severity 2 or more: every
    /// pending command is aborted, and ClearAllErrors must follow).
    #[must_use]
    pub fn is_severe(self) -> bool {
        self >= Self::Error
    }
}

/// An error number of the specification's list (§8.2) that this server sends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorCode {
    /// 0000: a line over the length limit, or a command that finds the queue full.
    BufferFull,
    /// 0001: a malformed tag, a tag still in use, or a tag of the wrong kind for the method.
    IllegalTag,
    /// 0002: column 6 is not a space.
    NoSpaceAtPos6,
    /// 0006: a pending or executing transaction was aborted (a severe error or AbortE).
    TransactionAborted,
    /// 0007: a byte outside 32–126, or a lone CR or LF.
    IllegalCharacter,
    /// 0008: StartSession in a session, or a command outside one.
    ProtocolError,
    /// 0501: a method of the specification that this server does not implement.
    UnsupportedCommand,
    /// 0502: the arguments do not have the method's form (count, kind, repeats, syntax).
    IncorrectArguments,
    /// 0504: a value outside its range, clamped to it (a warning).
    ArgumentOutOfRange,
    /// 0506: an argument of the specification this machine does not have (R(), Tool.A(), …).
    ArgumentNotSupported,
    /// 0507: a method name the specification does not define, or text after the command.
    IllegalCommand,
    /// 0509: an argument of the wrong type or value.
    BadArgument,
    /// 0510: a property the server does not have.
    BadProperty,
    /// 0511: the method could not produce its answer (a position without a finite value).
    ErrorProcessingMethod,
    /// 0512: StopAllDaemons with no daemon running (a warning).
    NoDaemonsAreActive,
    /// 0513: StopDaemon of a tag that has no daemon.
    DaemonDoesNotExist,
    /// 0514: the server is in its error state: ClearAllErrors first.
    UseClearAllErrors,
    /// 0515: OnMoveReportE while a move daemon runs.
    DaemonAlreadyExists,
    /// 1005: homing failed.
    ErrorDuringHome,
    /// 1006: no contact within the search distance of a PtMeas.
    SurfaceNotFound,
    /// 1010: IJK(0,0,0), or no probing direction.
    VectorHasNoNorm,
    /// 1011: a move before Home.
    UnableToMove,
    /// 1502: a tool name the machine does not have.
    ToolNotFound,
    /// 1503: FoundTool before FindTool.
    ToolNotDefined,
    /// 2500: a target outside the machine's reach.
    MachineLimit,
    /// 2504: a move through an artifact or its stand.
    Collision,
}

impl ErrorCode {
    /// Every code, in the order of the specification's list.
    pub const ALL: [Self; 26] = [
        Self::BufferFull,
        Self::IllegalTag,
        Self::NoSpaceAtPos6,
        Self::TransactionAborted,
        Self::IllegalCharacter,
        Self::ProtocolError,
        Self::UnsupportedCommand,
        Self::IncorrectArguments,
        Self::ArgumentOutOfRange,
        Self::ArgumentNotSupported,
        Self::IllegalCommand,
        Self::BadArgument,
        Self::BadProperty,
        Self::ErrorProcessingMethod,
        Self::NoDaemonsAreActive,
        Self::DaemonDoesNotExist,
        Self::UseClearAllErrors,
        Self::DaemonAlreadyExists,
        Self::ErrorDuringHome,
        Self::SurfaceNotFound,
        Self::VectorHasNoNorm,
        Self::UnableToMove,
        Self::ToolNotFound,
        Self::ToolNotDefined,
        Self::MachineLimit,
        Self::Collision,
    ];

    /// The four-digit number (`F2`).
    #[must_use]
    pub fn number(self) -> u16 {
        self.entry().0
    }

    /// The default severity of the specification's list.
    #[must_use]
    pub fn severity(self) -> Severity {
        self.entry().1
    }

    /// The text the specification prescribes for the number.
    #[must_use]
    pub fn text(self) -> &'static str {
        self.entry().2
    }

    /// The code of a number, when this server knows it.
    #[must_use]
    pub fn from_number(n: u16) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.number() == n)
    }

    fn entry(self) -> (u16, Severity, &'static str) {
        use Severity::{Error, Info, UserError, Warning};
        match self {
            Self::BufferFull => (0, Info, "Buffer full"),
            Self::IllegalTag => (1, Error, "Illegal tag"),
            Self::NoSpaceAtPos6 => (2, Error, "No space at pos. 6"),
            Self::TransactionAborted => (6, Error, "Transaction aborted (Use ClearAllErrors To Continue)"),
            Self::IllegalCharacter => (7, UserError, "Illegal character"),
            Self::ProtocolError => (8, UserError, "Protocol error"),
            Self::UnsupportedCommand => (501, UserError, "Unsupported command"),
            Self::IncorrectArguments => (502, UserError, "Incorrect arguments"),
            Self::ArgumentOutOfRange => (504, Warning, "Argument out of range"),
            Self::ArgumentNotSupported => (506, UserError, "Argument not supported"),
            Self::IllegalCommand => (507, UserError, "Illegal command"),
            Self::BadArgument => (509, UserError, "Bad argument"),
            Self::BadProperty => (510, UserError, "Bad property"),
            Self::ErrorProcessingMethod => (511, UserError, "Error processing method"),
            Self::NoDaemonsAreActive => (512, Warning, "No daemons are active"),
            Self::DaemonDoesNotExist => (513, Error, "Daemon does not exist"),
            Self::UseClearAllErrors => (514, Error, "Use ClearAllErrors to continue"),
            Self::DaemonAlreadyExists => (515, Error, "Daemon already exists"),
            Self::ErrorDuringHome => (1005, UserError, "Error during home"),
            Self::SurfaceNotFound => (1006, Error, "Surface not found"),
            Self::VectorHasNoNorm => (1010, Error, "Vector has no norm"),
            Self::UnableToMove => (1011, Error, "Unable to move"),
            Self::ToolNotFound => (1502, UserError, "Tool not found"),
            Self::ToolNotDefined => (1503, UserError, "Tool not defined"),
            Self::MachineLimit => (2500, UserError, "Machine limit encountered [Move Out Of Limits]"),
            Self::Collision => (2504, UserError, "Collision"),
        }
    }
}

/// One error to send: the code, and the method (or server function) it is about (`F3`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WireError {
    /// The code.
    pub code: ErrorCode,
    /// The method name that caused it (`F3`): characters 33–126 except `"`, never empty.
    pub method: String,
}

impl WireError {
    /// `code` about `method`; a method name that cannot stand in a string becomes
    /// `CommandLine` (the name of the parsing step).
    #[must_use]
    pub fn new(code: ErrorCode, method: &str) -> Self {
        let ok = !method.is_empty() && method.bytes().all(|b| (33..=126).contains(&b) && b != b'"');
        Self {
            code,
            method: if ok {
                method.to_string()
            } else {
                "CommandLine".to_string()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_unique_and_texts_are_wire_safe() {
        let mut seen = std::collections::BTreeSet::new();
        for c in ErrorCode::ALL {
            assert!(seen.insert(c.number()), "{c:?}");
            assert!(c.number() <= 9999);
            assert_eq!(ErrorCode::from_number(c.number()), Some(c));
            assert!(c.text().bytes().all(|b| (32..=126).contains(&b) && b != b'"'));
        }
        assert_eq!(ErrorCode::from_number(9999), None);
        assert!(ErrorCode::UseClearAllErrors.severity().is_severe());
        assert!(!ErrorCode::ArgumentOutOfRange.severity().is_severe());
        assert_eq!(WireError::new(ErrorCode::Collision, "a b").method, "CommandLine");
    }
}
