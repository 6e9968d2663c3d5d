//! The line grammar of the specification (§6.1.4.2, §6.2): a command line into its tag, method
//! name and arguments, or the error the line deserves. Pure; no method is known here
//! ([`super::command`] types the arguments).
//!
//! - `Command :== (Tag | ETag) s Method`; a tag is `00001`–`99999` or `E0001`–`E9999`, column 6
//!   a space;
//! - `Method :== BasicName {s} "(" {s} [Argument {{s} "," {s} Argument}] {s} ")"`, nothing after;
//! - `Argument :== String | Number | Property | ETag | BasicName`, a property a dotted name with
//!   a list of numbers in parentheses;
//! - a number has an optional sign, at least one digit, at most 16 digits before the exponent,
//!   and an exponent of 1–3 digits; a string is at least one character 32–126 other than `"`.
//!
//! A method name may be dotted (`XX.Name`, the vendor extensions of §9.1; the server answers
//! them as unsupported).

use std::fmt;

use super::error::ErrorCode;

/// The longest line the server reads, in characters without the CR LF (§6.2).
pub const MAX_LINE: usize = 65_536;

/// Most digits a number may have before its exponent (§6.1.4.2).
pub const MAX_DIGITS: usize = 16;

/// The tag of a command (and of its responses).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Tag {
    /// A command tag, 1 … 99 999 (`00001` … `99999`).
    Command(u32),
    /// An event tag, 1 … 9 999 (`E0001` … `E9999`): the fast queue.
    Event(u16),
}

impl fmt::Display for Tag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Command(n) => write!(f, "{n:05}"),
            Self::Event(n) => write!(f, "E{n:04}"),
        }
    }
}

impl Tag {
    /// The tag of the five characters `s`, if they are one (`00000` and `E0000` are not).
    #[must_use]
    pub fn parse(s: &[u8]) -> Option<Self> {
        let digits = |d: &[u8]| -> Option<u32> {
            d.iter().try_fold(0u32, |acc, &b| {
                b.is_ascii_digit().then(|| acc * 10 + u32::from(b - b'0'))
            })
        };
        match s {
            [b'E', rest @ ..] if rest.len() == 4 => match digits(rest)? {
                0 => None,
                n => u16::try_from(n).ok().map(Self::Event),
            },
            _ if s.len() == 5 => match digits(s)? {
                0 => None,
                n => Some(Self::Command(n)),
            },
            _ => None,
        }
    }
}

/// The tag a response line carries: a command's, or `E0000` for what no command asked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ResponseTag {
    /// The tag of the command the response is about.
    Tag(Tag),
    /// `E0000`: unsolicited events and errors without a valid tag.
    Server,
}

impl fmt::Display for ResponseTag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Tag(t) => t.fmt(f),
            Self::Server => f.write_str("E0000"),
        }
    }
}

impl From<Tag> for ResponseTag {
    fn from(t: Tag) -> Self {
        Self::Tag(t)
    }
}

/// One argument of a method.
#[derive(Debug, Clone, PartialEq)]
pub enum Argument {
    /// A string, without its quotes.
    Str(String),
    /// A number (finite).
    Number(f64),
    /// A property: a dotted name and its numbers, e.g. `X(10)`, `Tool.PtMeasPar.Speed()`.
    Property {
        /// The dotted name.
        name: String,
        /// Its numbers (finite).
        args: Vec<f64>,
    },
    /// An event tag, e.g. the `E0001` of `StopDaemon(E0001)`.
    ETag(u16),
    /// A bare name, e.g. `MachineCsy`.
    Name(String),
}

/// A command line: its tag, method name and arguments.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// The tag.
    pub tag: Tag,
    /// The method name (dotted only for vendor extensions).
    pub name: String,
    /// The arguments, in order.
    pub args: Vec<Argument>,
}

/// Why a line is not a command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LineError {
    /// The line's tag, when its first five characters are one.
    pub tag: Option<Tag>,
    /// The method name, when it was read.
    pub method: Option<String>,
    /// The error to answer.
    pub code: ErrorCode,
    /// What is wrong, for people (logs and tests; the wire carries the code's text).
    pub detail: String,
}

/// Parse one line (without its CR LF).
pub fn parse_line(line: &[u8]) -> Result<Line, LineError> {
    let tag = line.get(..5).and_then(Tag::parse);
    let err = |code, detail: String| LineError {
        tag,
        method: None,
        code,
        detail,
    };
    if let Some(i) = line.iter().position(|b| !(32..=126).contains(b)) {
        return Err(err(
            ErrorCode::IllegalCharacter,
            format!("byte {} at column {} is outside 32-126", line[i], i + 1),
        ));
    }
    if line.len() > MAX_LINE {
        return Err(err(
            ErrorCode::BufferFull,
            format!("{} characters, more than {MAX_LINE}", line.len()),
        ));
    }
    let Some(tag) = tag else {
        return Err(err(
            ErrorCode::IllegalTag,
            "the first 5 characters are not a tag 00001-99999 or E0001-E9999".into(),
        ));
    };
    if line.get(5) != Some(&b' ') {
        return Err(err(ErrorCode::NoSpaceAtPos6, "column 6 must be a space".into()));
    }
    // All bytes are ASCII: the rest is a str.
    let text = std::str::from_utf8(&line[6..]).expect("ASCII");
    let mut p = Parser {
        s: text.as_bytes(),
        i: 0,
    };
    let name = p.name().ok_or_else(|| {
        err(
            ErrorCode::IllegalCommand,
            "the command must start with a method name at column 7".into(),
        )
    })?;
    let with_name = |code, detail: String| LineError {
        tag: Some(tag),
        method: Some(name.clone()),
        code,
        detail,
    };
    let args = p
        .arguments()
        .map_err(|(code, detail)| with_name(code, format!("{detail} at column {}", p.i + 7)))?;
    if p.i != p.s.len() {
        return Err(with_name(
            ErrorCode::IllegalCommand,
            format!(
                "text after the command's closing parenthesis at column {}",
                p.i + 7
            ),
        ));
    }
    Ok(Line { tag, name, args })
}

type Fail = (ErrorCode, String);

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    fn spaces(&mut self) {
        while self.peek() == Some(b' ') {
            self.i += 1;
        }
    }

    fn expect(&mut self, c: u8, what: &str) -> Result<(), Fail> {
        if self.peek() == Some(c) {
            self.i += 1;
            Ok(())
        } else {
            Err((ErrorCode::IncorrectArguments, format!("expected {what}")))
        }
    }

    fn basic_name(&mut self) -> Option<&str> {
        let start = self.i;
        if !self.peek()?.is_ascii_alphabetic() {
            return None;
        }
        while self.peek().is_some_and(|b| b.is_ascii_alphanumeric()) {
            self.i += 1;
        }
        Some(std::str::from_utf8(&self.s[start..self.i]).expect("ASCII"))
    }

    /// `BasicName {"." BasicName}`; `None` (nothing consumed) when there is none.
    fn name(&mut self) -> Option<String> {
        let start = self.i;
        self.basic_name()?;
        while self.peek() == Some(b'.') {
            let dot = self.i;
            self.i += 1;
            if self.basic_name().is_none() {
                self.i = dot;
                break;
            }
        }
        Some(
            std::str::from_utf8(&self.s[start..self.i])
                .expect("ASCII")
                .to_string(),
        )
    }

    /// `{s} "(" {s} [Argument {SCommaS Argument}] {s} ")"`.
    fn arguments(&mut self) -> Result<Vec<Argument>, Fail> {
        self.spaces();
        self.expect(b'(', "'(' after the method name")?;
        self.spaces();
        let mut args = Vec::new();
        if self.peek() == Some(b')') {
            self.i += 1;
            return Ok(args);
        }
        loop {
            args.push(self.argument()?);
            self.spaces();
            match self.peek() {
                Some(b',') => {
                    self.i += 1;
                    self.spaces();
                }
                Some(b')') => {
                    self.i += 1;
                    return Ok(args);
                }
                _ => return Err((ErrorCode::IncorrectArguments, "expected ',' or ')'".into())),
            }
        }
    }

    fn argument(&mut self) -> Result<Argument, Fail> {
        match self.peek() {
            Some(b'"') => self.string().map(Argument::Str),
            Some(b'+' | b'-' | b'.' | b'0'..=b'9') => self.number().map(Argument::Number),
            Some(b) if b.is_ascii_alphabetic() => {
                let name = self.name().expect("starts with a letter");
                let after = self.i;
                self.spaces();
                if self.peek() == Some(b'(') {
                    self.i += 1;
                    self.spaces();
                    let mut args = Vec::new();
                    if self.peek() != Some(b')') {
                        loop {
                            args.push(self.number()?);
                            self.spaces();
                            if self.peek() == Some(b',') {
                                self.i += 1;
                                self.spaces();
                            } else {
                                break;
                            }
                        }
                    }
                    self.expect(b')', "')' closing the property's numbers")?;
                    return Ok(Argument::Property { name, args });
                }
                self.i = after;
                if name.contains('.') {
                    return Err((
                        ErrorCode::IncorrectArguments,
                        format!("`{name}`: a dotted name must be a property with parentheses"),
                    ));
                }
                match Tag::parse(name.as_bytes()) {
                    Some(Tag::Event(n)) => Ok(Argument::ETag(n)),
                    _ => Ok(Argument::Name(name)),
                }
            }
            _ => Err((ErrorCode::IncorrectArguments, "expected an argument".into())),
        }
    }

    fn string(&mut self) -> Result<String, Fail> {
        self.i += 1;
        let start = self.i;
        while self.peek().is_some_and(|b| b != b'"') {
            self.i += 1;
        }
        if self.peek() != Some(b'"') {
            return Err((ErrorCode::BadArgument, "unterminated string".into()));
        }
        let s = std::str::from_utf8(&self.s[start..self.i])
            .expect("ASCII")
            .to_string();
        self.i += 1;
        if s.is_empty() {
            return Err((ErrorCode::BadArgument, "empty string".into()));
        }
        Ok(s)
    }

    /// `["+"|"-"] (Num{Num}["."]{Num} | "."Num{Num}) [("E"|"e")["+"|"-"]Num[Num[Num]]]`, at most
    /// 16 digits before the exponent. A malformed number is a bad argument (0509), as NIST's
    /// parser has it.
    fn number(&mut self) -> Result<f64, Fail> {
        let start = self.i;
        let bad = |m: &str| (ErrorCode::BadArgument, m.to_string());
        if !matches!(self.peek(), Some(b'+' | b'-' | b'.' | b'0'..=b'9')) {
            return Err((ErrorCode::IncorrectArguments, "expected a number".into()));
        }
        if matches!(self.peek(), Some(b'+' | b'-')) {
            self.i += 1;
        }
        let mut digits = 0;
        let count = |p: &mut Self| {
            let mut n = 0;
            while p.peek().is_some_and(|b| b.is_ascii_digit()) {
                p.i += 1;
                n += 1;
            }
            n
        };
        digits += count(self);
        if self.peek() == Some(b'.') {
            self.i += 1;
            digits += count(self);
        }
        if digits == 0 {
            return Err(bad("a number needs a digit"));
        }
        if digits > MAX_DIGITS {
            return Err(bad("a number has at most 16 digits"));
        }
        if matches!(self.peek(), Some(b'E' | b'e')) {
            self.i += 1;
            if matches!(self.peek(), Some(b'+' | b'-')) {
                self.i += 1;
            }
            let e = count(self);
            if !(1..=3).contains(&e) {
                return Err(bad("an exponent has 1 to 3 digits"));
            }
        }
        if matches!(self.peek(), Some(b'.' | b'0'..=b'9' | b'E' | b'e')) {
            return Err(bad("a malformed number"));
        }
        let text = std::str::from_utf8(&self.s[start..self.i]).expect("ASCII");
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err((
                ErrorCode::BadArgument,
                format!("{text} is beyond the range of a double"),
            )),
        }
    }
}

/// A number as a command line writes it: the shortest form that reads back to the same value
/// (at most 16 digits for any value read from a line; used to write commands, never
/// measurements, see [`super::response`]).
#[must_use]
pub fn command_number(v: f64) -> String {
    format!("{v:e}")
}

impl fmt::Display for Argument {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Str(s) => write!(f, "\"{s}\""),
            Self::Number(v) => f.write_str(&command_number(*v)),
            Self::Property { name, args } => {
                write!(f, "{name}(")?;
                for (k, v) in args.iter().enumerate() {
                    if k > 0 {
                        f.write_str(", ")?;
                    }
                    f.write_str(&command_number(*v))?;
                }
                f.write_str(")")
            }
            Self::ETag(n) => write!(f, "E{n:04}"),
            Self::Name(n) => f.write_str(n),
        }
    }
}

impl fmt::Display for Line {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}(", self.tag, self.name)?;
        for (k, a) in self.args.iter().enumerate() {
            if k > 0 {
                f.write_str(", ")?;
            }
            a.fmt(f)?;
        }
        f.write_str(")")
    }
}
