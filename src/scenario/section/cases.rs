//! `[[case]]`: the identification cases, their spheres and unknowns.

use super::Validator;
use crate::loader::spans::Seg;
use crate::scenario::ScenarioError;
use std::collections::BTreeSet;

use crate::identify::Unknown;
use crate::scenario::file::CaseFile;
use crate::scenario::limits::{MAX_CASES, MAX_NAME_CHARS};
use crate::scenario::{Artifact, Case};

impl Validator<'_> {
    pub(crate) fn cases(
        &self,
        list: &[CaseFile],
        artifacts: &[Artifact],
    ) -> Result<Vec<Case>, ScenarioError> {
        let v = self;
        let k = Seg::Key;
        if list.is_empty() {
            return Err(v.err(&[k("case")], "expected at least one [[case]]"));
        }
        if list.len() > MAX_CASES {
            return Err(v.err(
                &[k("case"), Seg::Index(MAX_CASES)],
                format!("expected at most {MAX_CASES} cases, found {}", list.len()),
            ));
        }
        let mut names = BTreeSet::new();
        let mut cases = Vec::new();
        for (ci, c) in list.iter().enumerate() {
            let at = |key| [k("case"), Seg::Index(ci), k(key)];
            if c.name.trim().is_empty()
                || c.name.chars().count() > MAX_NAME_CHARS
                || c.name.chars().any(char::is_control)
            {
                return Err(v.err(
                    &at("name"),
                    format!(
                        "expected a case name of 1 … {MAX_NAME_CHARS} printable characters, found {:?}",
                        c.name
                    ),
                ));
            }
            if !names.insert(c.name.clone()) {
                return Err(v.err(&at("name"), format!("duplicate case name `{}`", c.name)));
            }
            let spheres: Vec<usize> = match &c.spheres {
                None => (0..artifacts.len()).collect(),
                Some(list) => {
                    let mut seen = BTreeSet::new();
                    let mut out = Vec::new();
                    for (j, &s) in list.iter().enumerate() {
                        let p = [&at("spheres")[..], &[Seg::Index(j)]].concat();
                        if s == 0 || s > artifacts.len() {
                            return Err(v.err(
                                &p,
                                format!("sphere {s} does not exist: expected 1 … {}", artifacts.len()),
                            ));
                        }
                        if !seen.insert(s) {
                            return Err(v.err(&p, format!("sphere {s} listed twice")));
                        }
                        out.push(s - 1);
                    }
                    if out.is_empty() {
                        return Err(v.err(&at("spheres"), "expected at least one sphere"));
                    }
                    out
                }
            };
            let mut unknowns = Vec::new();
            for (j, name) in c.unknowns.iter().enumerate() {
                let p = [&at("unknowns")[..], &[Seg::Index(j)]].concat();
                let mut u: Unknown = name
                    .parse()
                    .map_err(|e: crate::identify::ParseUnknownError| v.err(&p, e.to_string()))?;
                if let Unknown::Radius(_) = u {
                    // One R shared by the case's spheres: it is the radius of each of them.
                    u = Unknown::Radius(spheres[0]);
                }
                if unknowns.contains(&u) {
                    return Err(v.err(&p, format!("`{name}` listed twice")));
                }
                if matches!(u, Unknown::Backlash(_)) {
                    return Err(v.err(
                        &p,
                        format!(
                            "`{name}` (ball-screw backlash) needs a flank model for every touch: `pcmm sweep` adds b0 b1 b2 to a case through `[sweep] flank_models`"
                        ),
                    ));
                }
                if let Some(s) = u.sphere()
                    && !spheres.contains(&s)
                {
                    return Err(v.err(
                        &p,
                        format!(
                            "`{name}` refers to sphere {} which this case does not touch",
                            s + 1
                        ),
                    ));
                }
                if let Unknown::Radius(first) = u {
                    let r0 = artifacts[first].radius;
                    if let Some(&other) = spheres.iter().find(|&&s| artifacts[s].radius != r0) {
                        return Err(v.err(
                            &p,
                            format!(
                                "unknown `R` is one radius shared by the case's spheres, but sphere {} is {} mm across and sphere {} {} mm: give the spheres one diameter or leave R known",
                                first + 1,
                                artifacts[first].radius * 2e3,
                                other + 1,
                                artifacts[other].radius * 2e3
                            ),
                        ));
                    }
                }
                unknowns.push(u);
            }
            if unknowns.is_empty() {
                return Err(v.err(&at("unknowns"), "expected at least one unknown"));
            }
            let paper_rods = match c.paper_rod_length_mm {
                None => None,
                Some(l) => {
                    let mut out = [0.0; 3];
                    for (i, x) in l.iter().enumerate() {
                        out[i] =
                            v.positive_mm(&[&at("paper_rod_length_mm")[..], &[Seg::Index(i)]].concat(), *x)?;
                    }
                    Some(out)
                }
            };
            cases.push(Case {
                name: c.name.clone(),
                unknowns,
                spheres,
                paper_rods,
            });
        }
        Ok(cases)
    }
}
