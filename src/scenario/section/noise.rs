//! `[noise]`: the encoder noise of analytic mode.

use super::Validator;
use crate::loader::spans::Seg;
use crate::loader::text::shown;
use crate::scenario::ScenarioError;
use crate::scenario::file::NoiseFile;
use crate::scenario::limits::MAX_Q_SIGMA_UM;

impl Validator<'_> {
    /// σ of the readings, µm.
    pub(crate) fn noise(&self, noise: &NoiseFile) -> Result<f64, ScenarioError> {
        let v = self;
        let k = Seg::Key;
        let sigma_um = noise.q_sigma_um;
        if !(sigma_um.is_finite() && (0.0..=MAX_Q_SIGMA_UM).contains(&sigma_um)) {
            return Err(v.err(
                &[k("noise"), k("q_sigma_um")],
                format!(
                    "expected a standard deviation in µm in [0, {MAX_Q_SIGMA_UM}], found {}",
                    shown(sigma_um)
                ),
            ));
        }
        Ok(sigma_um)
    }
}
