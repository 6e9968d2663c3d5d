//! Response lines (§6.2.2.2): `tag &`, `tag %`, `tag # data`, `tag ! Error(F1, F2, "F3",
//! "text")`; and the numbers in them, written with a fixed number of decimals (never a
//! shortest round-trip form, never NaN or infinity, at most 16 digits). Pure.

use std::fmt;

use super::error::{Severity, WireError};
use super::syntax::{MAX_DIGITS, ResponseTag};

/// Decimals of the numbers the server writes: lengths in mm to the nanometre.
pub const DECIMALS: usize = 6;

/// A finite number for a response line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(f64);

impl Num {
    /// `v` when it is finite.
    #[must_use]
    pub fn new(v: f64) -> Option<Self> {
        v.is_finite().then_some(Self(v))
    }

    /// Its value.
    #[must_use]
    pub fn value(self) -> f64 {
        self.0
    }
}

impl fmt::Display for Num {
    /// [`DECIMALS`] decimals, fewer when the integer part is long (at most 16 digits in all);
    /// beyond 16 integer digits a mantissa of 16 digits (cut) and an exponent. `-0.000000` is written
    /// `0.000000`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let digits = |s: &str| s.bytes().filter(u8::is_ascii_digit).count();
        for dec in (0..=DECIMALS).rev() {
            let s = format!("{v:.dec$}");
            if digits(&s) <= MAX_DIGITS {
                let zero = s.bytes().all(|b| matches!(b, b'-' | b'0' | b'.'));
                return f.write_str(if zero { s.trim_start_matches('-') } else { &s });
            }
        }
        // 16 digits of the mantissa, cut (not rounded: f64::MAX must not round to infinity).
        let s = format!("{v:.16e}");
        let (mantissa, exp) = s.split_once('e').expect("an exponent");
        write!(f, "{}e{exp}", &mantissa[..mantissa.len() - 1])
    }
}

/// One response line.
#[derive(Debug, Clone, PartialEq)]
pub enum Response {
    /// `tag &`: the command was read and accepted.
    Ack(ResponseTag),
    /// `tag %`: the transaction is complete.
    Done(ResponseTag),
    /// `tag # data`.
    Data(ResponseTag, String),
    /// `tag ! Error(F1, F2, "F3", "text")`, with the severity to send.
    Error(ResponseTag, Severity, WireError),
}

impl fmt::Display for Response {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Ack(t) => write!(f, "{t} &"),
            Self::Done(t) => write!(f, "{t} %"),
            Self::Data(t, d) => write!(f, "{t} # {d}"),
            Self::Error(t, sev, e) => write!(
                f,
                "{t} ! Error({}, {:04}, \"{}\", \"{}\")",
                sev.digit(),
                e.code.number(),
                e.method,
                e.code.text()
            ),
        }
    }
}

/// `Name(v1, v2, …)` with each value written as [`Num`].
#[must_use]
pub fn property(name: &str, values: &[Num]) -> String {
    let v: Vec<String> = values.iter().map(ToString::to_string).collect();
    format!("{name}({})", v.join(", "))
}

/// Properties joined by `, ` (a PropertyList).
#[must_use]
pub fn list(items: &[String]) -> String {
    items.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ippdme::error::ErrorCode;
    use crate::ippdme::syntax::Tag;

    fn n(v: f64) -> String {
        Num::new(v).unwrap().to_string()
    }

    #[test]
    fn numbers_have_fixed_decimals_and_at_most_16_digits() {
        assert_eq!(n(0.1 + 0.2), "0.300000");
        assert_eq!(n(99.93), "99.930000");
        assert_eq!(n(-17.148), "-17.148000");
        assert_eq!(n(-0.0), "0.000000");
        assert_eq!(n(-1e-9), "0.000000");
        assert_eq!(n(1e-7 * 6.0), "0.000001");
        assert_eq!(n(1234567890.123456), "1234567890.123456");
        assert_eq!(n(12345678901.5), "12345678901.50000");
        assert_eq!(n(1e15), "1000000000000000");
        assert_eq!(n(1e300), "1.000000000000000e300");
        assert!(Num::new(f64::NAN).is_none());
        assert!(Num::new(f64::INFINITY).is_none());
        for v in [
            1e300,
            -1e17,
            9_999_999_999.999_999_9,
            0.5e-300,
            f64::MAX,
            f64::MIN_POSITIVE,
        ] {
            let s = n(v);
            assert!(
                s.bytes()
                    .take_while(|b| *b != b'e')
                    .filter(u8::is_ascii_digit)
                    .count()
                    <= 16,
                "{s}"
            );
            let back: f64 = s.parse().unwrap();
            assert!((back - v).abs() <= 1e-6 + 1e-15 * v.abs(), "{v} -> {s}");
        }
    }

    #[test]
    fn lines_as_the_specification_writes_them() {
        let t = ResponseTag::Tag(Tag::Command(9));
        let xyz: Vec<String> = [("X", 10.0), ("Y", 20.0), ("Z", 2.0)]
            .iter()
            .map(|(k, v)| property(k, &[Num::new(*v).unwrap()]))
            .collect();
        assert_eq!(
            Response::Data(t, list(&xyz)).to_string(),
            "00009 # X(10.000000), Y(20.000000), Z(2.000000)"
        );
        assert_eq!(Response::Ack(t).to_string(), "00009 &");
        assert_eq!(
            Response::Done(ResponseTag::Tag(Tag::Event(53))).to_string(),
            "E0053 %"
        );
        let e = WireError::new(ErrorCode::MachineLimit, "GoTo");
        assert_eq!(
            Response::Error(t, e.code.severity(), e).to_string(),
            "00009 ! Error(3, 2500, \"GoTo\", \"Machine limit encountered [Move Out Of Limits]\")"
        );
        let e = WireError::new(ErrorCode::IllegalTag, "CommandLine");
        assert_eq!(
            Response::Error(ResponseTag::Server, e.code.severity(), e).to_string(),
            "E0000 ! Error(2, 0001, \"CommandLine\", \"Illegal tag\")"
        );
    }
}
