//! The identification's iterations as rerun scalars (the solver's observer).

use super::draw::slug;
use super::recorder::Recorder;
use crate::identify::{Identification, IdentifyObserver, IterState};

impl IdentifyObserver for Recorder {
    fn observe_iter(&mut self, s: &IterState<'_>) {
        self.rec.set_time_sequence("iteration", s.iteration as i64);
        let base = format!("cases/{}/identify", self.case_slug);
        let _ = self.rec.log(
            format!("{base}/residual_rms_mm2"),
            &rerun::Scalars::single(s.residual_rms * 1e6),
        );
        for (u, v) in s.unknowns.iter().zip(s.theta.iter()) {
            let name = slug(&u.to_string());
            let _ = self.rec.log(
                format!("{base}/value_mm/{name}"),
                &rerun::Scalars::single(v * 1e3),
            );
            if let Some(t) = &self.truth {
                let _ = self.rec.log(
                    format!("{base}/error_um/{name}"),
                    &rerun::Scalars::single((v - t.get(*u)) * 1e6),
                );
            }
        }
    }

    fn observe_final(&mut self, r: &Identification) {
        if !r.converged() {
            self.event(
                "WARN",
                format!("case {}: not converged ({:?})", self.case_slug, r.termination),
            );
        }
        if let Some(s) = &r.statistics {
            for combo in s.null_space_text() {
                self.event(
                    "WARN",
                    format!("case {}: not identifiable: {combo}", self.case_slug),
                );
            }
        }
    }
}
