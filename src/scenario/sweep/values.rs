//! Reading the values of the `[sweep]` table: arrays, numbers, names; errors with the key
//! and its line.

use toml::Value;

use crate::loader::key_lines::KeyLines;
use crate::loader::spans::Seg;
use crate::scenario::ScenarioError;

pub(crate) struct Ctx<'a> {
    pub(crate) file: &'a str,
    pub(crate) lines: &'a KeyLines,
}

impl Ctx<'_> {
    pub(crate) fn err(
        &self,
        path: &[&str],
        index: Option<usize>,
        message: impl Into<String>,
    ) -> ScenarioError {
        let mut segs: Vec<Seg<'_>> = path.iter().map(|k| Seg::Key(k)).collect();
        let mut key = path.join(".");
        if let Some(i) = index {
            segs.push(Seg::Index(i));
            key.push_str(&format!("[{i}]"));
        }
        ScenarioError::Invalid {
            file: self.file.to_string(),
            line: self.lines.line(&segs),
            key,
            message: message.into(),
        }
    }

    /// A non-empty array under `path`.
    pub(crate) fn array<'v>(
        &self,
        path: &[&str],
        v: &'v Value,
        what: &str,
    ) -> Result<&'v [Value], ScenarioError> {
        match v {
            Value::Array(a) if a.is_empty() => Err(self.err(
                path,
                None,
                format!("empty axis: give at least one value ({what})"),
            )),
            Value::Array(a) => Ok(a),
            other => Err(self.err(
                path,
                None,
                format!("expected an array of {what}, found {}", other.type_str()),
            )),
        }
    }

    pub(crate) fn number(
        &self,
        path: &[&str],
        index: Option<usize>,
        v: &Value,
        what: &str,
    ) -> Result<f64, ScenarioError> {
        let x = match v {
            Value::Integer(i) => *i as f64,
            Value::Float(f) => *f,
            Value::String(s) => {
                return Err(self.err(
                    path,
                    index,
                    format!("expected {what} as a number, found the string \"{s}\" (the unit is in the key's name)"),
                ));
            }
            other => {
                return Err(self.err(
                    path,
                    index,
                    format!("expected {what}, found {}", other.type_str()),
                ));
            }
        };
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(path, index, format!("expected {what} ≥ 0, found {x}")))
        }
    }

    pub(crate) fn numbers(&self, path: &[&str], v: &Value, what: &str) -> Result<Vec<f64>, ScenarioError> {
        self.array(path, v, what)?
            .iter()
            .enumerate()
            .map(|(i, x)| self.number(path, Some(i), x, what))
            .collect()
    }

    /// Numbers under `path`, each in [0, `max`] (`unit`) and each once to 10⁻⁶ of the unit (the
    /// resolution of a grid point's key: closer values would be one point twice): the same
    /// limits as the same value under `[twin]` or `[probe]`.
    pub(crate) fn bounded_numbers(
        &self,
        path: &[&str],
        v: &Value,
        what: &str,
        max: f64,
        unit: &str,
    ) -> Result<Vec<f64>, ScenarioError> {
        let x = self.numbers(path, v, what)?;
        for (i, &x) in x.iter().enumerate() {
            self.at_most(path, Some(i), x, max, what, unit)?;
        }
        self.once(path, &key_resolution(&x))?;
        Ok(x)
    }

    /// `x` (≥ 0, finite) at most `max`.
    pub(crate) fn at_most(
        &self,
        path: &[&str],
        index: Option<usize>,
        x: f64,
        max: f64,
        what: &str,
        unit: &str,
    ) -> Result<f64, ScenarioError> {
        if x <= max {
            Ok(x)
        } else {
            Err(self.err(
                path,
                index,
                format!("expected {what} ≥ 0, at most {max} {unit}, found {x}"),
            ))
        }
    }

    /// Every value of an axis once: a repeated one (`0.0` beside `-0.0` too) would make
    /// repeated grid points.
    pub(crate) fn once<T: PartialEq>(&self, path: &[&str], values: &[T]) -> Result<(), ScenarioError> {
        for (i, x) in values.iter().enumerate() {
            if let Some(j) = values[..i].iter().position(|y| y == x) {
                return Err(self.err(
                    path,
                    Some(i),
                    format!("the value at [{j}] listed twice: expected each value of an axis once"),
                ));
            }
        }
        Ok(())
    }

    pub(crate) fn strings<'v>(
        &self,
        path: &[&str],
        v: &'v Value,
        what: &str,
    ) -> Result<Vec<(usize, &'v str)>, ScenarioError> {
        self.array(path, v, what)?
            .iter()
            .enumerate()
            .map(|(i, x)| match x {
                Value::String(s) => Ok((i, s.as_str())),
                other => Err(self.err(
                    path,
                    Some(i),
                    format!("expected {what} (a string), found {}", other.type_str()),
                )),
            })
            .collect()
    }

    pub(crate) fn choice<T: Copy>(
        &self,
        path: &[&str],
        v: &Value,
        what: &str,
        parse: impl Fn(&str) -> Option<T>,
        names: &str,
    ) -> Result<Vec<T>, ScenarioError> {
        let mut out = Vec::new();
        for (i, s) in self.strings(path, v, what)? {
            let t = parse(s).ok_or_else(|| {
                self.err(
                    path,
                    Some(i),
                    format!("unknown {what} \"{s}\": expected one of {names}"),
                )
            })?;
            out.push(t);
        }
        Ok(out)
    }
}

pub(crate) fn um(v: Vec<f64>) -> Vec<f64> {
    v.into_iter().map(|x| x * 1e-6).collect()
}

/// Values as a grid point's key tells them apart: to 10⁻⁶ of their unit (µm for the play and
/// probe axes; `backlash_um` compares its metres × 10⁶ the same way).
pub(crate) fn key_resolution(values: &[f64]) -> Vec<f64> {
    values.iter().map(|v| (v * 1e6).round()).collect()
}
