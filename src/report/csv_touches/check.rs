//! Checks of readings against the nominal machine, for `pcmm identify`: a carriage outside its
//! travel, three readings no tip position joins.

use super::TouchCsvError;
use crate::identify::Touch;
use crate::kinematics::{KinematicsError, Params, Stroke};

/// Refuse a reading the machine cannot give, naming the line, the value in mm and why: a
/// carriage outside its travel (`q + Δq` beyond `stroke`, with the nominal Δq), or three
/// readings that no tip position of the `nominal` machine joins (no real forward kinematics)
/// while other rows of the file have one. When no row has one, the nominal machine, not the
/// file, is what is wrong: the fit reports it.
pub fn check_readings(
    rows: &[(usize, Touch)],
    file: &str,
    nominal: &Params,
    stroke: &Stroke,
) -> Result<(), TouchCsvError> {
    use crate::loader::text::shown;
    let mm = |v: f64| shown(v * 1e3);
    let err = |line: usize, message: String| TouchCsvError {
        file: file.to_string(),
        line,
        message,
    };
    for (line, t) in rows {
        for i in 0..3 {
            let q = t.q[i] + nominal.dq[i];
            if !(stroke.min..=stroke.max).contains(&q) {
                return Err(err(
                    *line,
                    format!(
                        "column `q{i}_mm` = {} mm is outside the carriage travel: with the nominal Δq{i} = {} mm the carriage would stand at {} mm, beyond the stroke [{}, {}] mm (`[machine] stroke_mm`): no reading of this machine can be there",
                        mm(t.q[i]),
                        mm(nominal.dq[i]),
                        mm(q),
                        mm(stroke.min),
                        mm(stroke.max)
                    ),
                ));
            }
        }
    }
    let joins = |t: &Touch| crate::kinematics::forward(nominal, &t.q);
    if rows.iter().any(|(_, t)| joins(t).is_ok()) {
        for (line, t) in rows {
            if let Err(e) = joins(t) {
                let why = match e {
                    KinematicsError::NoAssembly { .. } => format!(
                        "no tip position joins them on the nominal machine (rods {} / {} / {} mm: the carriages are too far apart for them, no real forward kinematics)",
                        mm(nominal.rod[0]),
                        mm(nominal.rod[1]),
                        mm(nominal.rod[2])
                    ),
                    KinematicsError::IllPosed { .. } => {
                        "the forward kinematics is ill-posed there (every carriage near 0 mm)".to_string()
                    }
                    other => format!("no tip position on the nominal machine ({other})"),
                };
                return Err(err(
                    *line,
                    format!(
                        "readings q = ({}, {}, {}) mm: {why}: a misread encoder, or a row of another machine?",
                        mm(t.q[0]),
                        mm(t.q[1]),
                        mm(t.q[2])
                    ),
                ));
            }
        }
    }
    Ok(())
}
