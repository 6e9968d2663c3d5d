//! URDF loader: text → validated mechanism (and its derived virtual-link model), or an error
//! naming the file. No panic, no hang; what is accepted is finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pcmm::urdf::parse_urdf;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parse_urdf(text, "fuzz.urdf") {
        Ok(m) => {
            for l in &m.links {
                assert!(l.mass.is_finite() && l.mass >= 0.0);
                assert!(l.inertia.iter().all(|v| v.is_finite()));
            }
            for j in &m.joints {
                assert!(j.origin.translation.vector.iter().all(|v| v.is_finite()));
                assert!(j.axis.iter().all(|v| v.is_finite()));
                if let Some(d) = &j.drive {
                    assert!(d.count_length().is_finite() && d.count_length() > 0.0);
                    assert!(d.max_speed > 0.0 && d.max_accel > 0.0);
                }
            }
            for c in &m.closures {
                assert!(
                    c.parent_anchor
                        .iter()
                        .chain(c.child_anchor.iter())
                        .all(|v| v.is_finite())
                );
            }
            if let Ok(vl) = m.virtual_link() {
                assert!(vl.params.rod.iter().all(|v| v.is_finite()) && vl.params.probe.is_finite());
            }
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("fuzz.urdf"), "{msg}");
        }
    }
});
