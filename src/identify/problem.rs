use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

use super::Unknown;
use crate::kinematics::{KinematicsError, Params, forward_many, param_jacobian, tip_gradient_row_at};

/// One touch of the probe on a sphere artifact, from any source (analytic simulation, the
/// physics twin, a real machine's CSV).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Touch {
    /// Encoder-derived carriage positions `q^m` at the trigger (m).
    pub q: [f64; 3],
    /// Index of the sphere touched (0-based).
    pub sphere: usize,
    /// Direction of the probe's motion at contact (unit vector, into the surface), if known.
    pub approach: Option<[f64; 3]>,
}

/// Everything the evaluating equations depend on: kinematic parameters and the artifacts.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Kinematic parameters of the virtual link model.
    pub params: Params,
    /// Sphere centres (m).
    pub centers: Vec<Vector3<f64>>,
    /// Effective radius per sphere: sphere radius + probe-ball radius (m).
    pub radii: Vec<f64>,
    /// Ball-screw backlash and the flank of each touch (none by default: the paper's model).
    pub backlash: Backlash,
    /// Per touch (in the order of the problem's touches), the stylus's effective radius along
    /// that touch's contact normal less the one in `radii` (m): a qualified pre-travel map.
    /// Empty: none (every touch at `radii`).
    pub probe_offsets: Vec<f64>,
}

impl Model {
    /// The radius of touch `j` on sphere `k`: `radii[k]` plus the touch's probe offset (m).
    #[must_use]
    pub fn touch_radius(&self, j: usize, k: usize) -> f64 {
        self.radii[k] + self.probe_offsets.get(j).copied().unwrap_or(0.0)
    }
}

/// Ball-screw backlash in the virtual link model. The encoder reads the nut; the carriage sits
/// `b_i/2` beyond it on the side it bears on, so the virtual carriage of touch `j` is
/// `q_i = q^m_i + Δq_i + s_ji·b_i/2` with `s_ji = +1` when carriage `i` bears outward on its
/// nut (carriage − nut = +b_i/2: the gravity preload alone gives this) and `−1` inward.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Backlash {
    /// Full backlash width `b_i` of each axis (m).
    pub width: [f64; 3],
    /// The sign `s_ji` per touch (in the order of the problem's touches) and axis; empty: no
    /// backlash term (every touch as if `s = 0`).
    pub bearing: Vec<[f64; 3]>,
}

impl Backlash {
    /// The virtual-carriage offset `s_ji·b_i/2` of touch `j` (m).
    #[must_use]
    pub fn offset(&self, j: usize) -> [f64; 3] {
        match self.bearing.get(j) {
            Some(s) => std::array::from_fn(|i| s[i] * self.width[i] * 0.5),
            None => [0.0; 3],
        }
    }

    /// The encoder reading `q` of touch `j` shifted by its offset (m).
    #[must_use]
    pub fn shifted(&self, j: usize, q: &[f64; 3]) -> [f64; 3] {
        if self.bearing.is_empty() {
            return *q;
        }
        let o = self.offset(j);
        [q[0] + o[0], q[1] + o[1], q[2] + o[2]]
    }
}

impl Model {
    /// Current value of `u` in this model (m).
    #[must_use]
    pub fn get(&self, u: Unknown) -> f64 {
        match u {
            Unknown::Rod(i) => self.params.rod[i],
            Unknown::Dq(i) => self.params.dq[i],
            Unknown::Probe => self.params.probe,
            Unknown::SphereX(k) => self.centers[k].x,
            Unknown::SphereY(k) => self.centers[k].y,
            Unknown::SphereZ(k) => self.centers[k].z,
            Unknown::Radius(k) => self.radii[k],
            Unknown::Backlash(i) => self.backlash.width[i],
        }
    }

    /// Set `u` to `v` (m). [`Unknown::Radius`] sets that sphere's radius only
    /// ([`Problem::update_model`] sets every touched sphere's).
    pub fn set(&mut self, u: Unknown, v: f64) {
        match u {
            Unknown::Rod(i) => self.params.rod[i] = v,
            Unknown::Dq(i) => self.params.dq[i] = v,
            Unknown::Probe => self.params.probe = v,
            Unknown::SphereX(k) => self.centers[k].x = v,
            Unknown::SphereY(k) => self.centers[k].y = v,
            Unknown::SphereZ(k) => self.centers[k].z = v,
            Unknown::Radius(k) => self.radii[k] = v,
            Unknown::Backlash(i) => self.backlash.width[i] = v,
        }
    }
}

/// Reusable working space of [`Problem::linearize_with`] and [`Problem::residuals_with`]: the
/// Gauss-Newton loop evaluates the same problem many times. Contents on entry do not matter.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    qm: Vec<[f64; 3]>,
    tips: Vec<Vector3<f64>>,
    rows: Vec<[f64; 10]>,
}

/// An identification problem: the touches, the unknowns and the known (or starting) values of
/// every parameter. Holds no solver state.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The touches, one evaluating equation each.
    pub touches: Vec<Touch>,
    /// The parameters to estimate, in the order of the parameter vector.
    pub unknowns: Vec<Unknown>,
    /// Known values of the fixed parameters and starting values of the unknowns.
    pub base: Model,
}

impl Problem {
    /// The starting parameter vector (m).
    ///
    /// # Panics
    /// If an unknown names a sphere the base model does not have ([`Problem::check_start`]
    /// says so without panicking).
    #[must_use]
    pub fn initial(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.unknowns.len(),
            self.unknowns.iter().map(|u| self.base.get(*u)),
        )
    }

    /// The model with the unknowns set to `theta` (m).
    #[must_use]
    pub fn model(&self, theta: &DVector<f64>) -> Model {
        let mut m = self.base.clone();
        self.update_model(&mut m, theta);
        m
    }

    /// Set the unknowns of `model` to `theta` (m), leaving the other parameters as they are:
    /// on a model from [`Problem::model`], the same as a new one, without allocating.
    /// A shared radius [`Unknown::Radius`] is set on every sphere the problem touches.
    pub fn update_model(&self, model: &mut Model, theta: &DVector<f64>) {
        for (u, v) in self.unknowns.iter().zip(theta.iter()) {
            if let Unknown::Radius(_) = u {
                for t in &self.touches {
                    model.radii[t.sphere] = *v;
                }
            }
            model.set(*u, *v);
        }
    }

    /// Whether the problem is well formed for `model`: every touch and every unknown names a
    /// sphere of the model, and an unknown shared radius `R` belongs to a touched sphere whose
    /// radius every touched sphere has (one R for spheres of different sizes would fit the
    /// wrong model). The error says which.
    pub fn check_start(&self, model: &Model) -> Result<(), String> {
        let n = model.centers.len().min(model.radii.len());
        if let Some(t) = self.touches.iter().find(|t| t.sphere >= n) {
            return Err(format!(
                "a touch is on sphere {}, but the model has {n} sphere(s)",
                t.sphere + 1
            ));
        }
        for u in &self.unknowns {
            let k = match *u {
                Unknown::SphereX(k) | Unknown::SphereY(k) | Unknown::SphereZ(k) | Unknown::Radius(k) => k,
                _ => continue,
            };
            if k >= n {
                return Err(format!(
                    "unknown `{u}` refers to sphere {}, but the model has {n} sphere(s)",
                    k + 1
                ));
            }
            if let Unknown::Radius(k) = *u {
                if !self.touches.iter().any(|t| t.sphere == k) {
                    return Err(format!(
                        "unknown `R` is the radius of sphere {}, which no touch is on",
                        k + 1
                    ));
                }
                if let Some(t) = self
                    .touches
                    .iter()
                    .find(|t| model.radii[t.sphere] != model.radii[k])
                {
                    return Err(format!(
                        "unknown `R` is shared by the touched spheres, but sphere {} has R = {} mm and sphere {} R = {} mm",
                        k + 1,
                        model.radii[k] * 1e3,
                        t.sphere + 1,
                        model.radii[t.sphere] * 1e3
                    ));
                }
            }
        }
        Ok(())
    }

    /// Evaluating equations (eq. 6) `f_j = ‖x_j − c_k‖² − R_k²` (m²) for every touch.
    pub fn residuals(&self, model: &Model) -> Result<DVector<f64>, KinematicsError> {
        let mut f = DVector::zeros(self.touches.len());
        self.residuals_into(model, &mut f)?;
        Ok(f)
    }

    /// [`Problem::residuals`] into `f` (length: the number of touches).
    pub fn residuals_into(&self, model: &Model, f: &mut DVector<f64>) -> Result<(), KinematicsError> {
        self.residuals_with(model, f, &mut Scratch::default())
    }

    /// [`Problem::residuals_into`] with reusable scratch space.
    pub(crate) fn residuals_with(
        &self,
        model: &Model,
        f: &mut DVector<f64>,
        scratch: &mut Scratch,
    ) -> Result<(), KinematicsError> {
        self.tips(model, scratch)?;
        for (j, ((fj, t), x)) in f
            .as_mut_slice()
            .iter_mut()
            .zip(&self.touches)
            .zip(&scratch.tips)
            .enumerate()
        {
            let r = model.touch_radius(j, t.sphere);
            *fj = (x - model.centers[t.sphere]).norm_squared() - r * r;
        }
        Ok(())
    }

    /// The tip of every touch into `scratch.tips`, by the batched forward kinematics; the
    /// first touch without one is the error.
    fn tips(&self, model: &Model, scratch: &mut Scratch) -> Result<(), KinematicsError> {
        scratch.qm.clear();
        let b = &model.backlash;
        scratch
            .qm
            .extend(self.touches.iter().enumerate().map(|(j, t)| b.shifted(j, &t.q)));
        scratch.tips.resize(self.touches.len(), Vector3::zeros());
        match forward_many(&model.params, &scratch.qm, &mut scratch.tips)
            .into_iter()
            .next()
        {
            Some((_, e)) => Err(e),
            None => Ok(()),
        }
    }

    /// Residuals and the analytic Jacobian `∂f/∂θ` (eq. 9; rows touches, columns unknowns; m).
    pub fn linearize(&self, model: &Model) -> Result<(DVector<f64>, DMatrix<f64>), KinematicsError> {
        let mut f = DVector::zeros(self.touches.len());
        let mut jac = DMatrix::zeros(self.touches.len(), self.unknowns.len());
        self.linearize_into(model, &mut f, &mut jac)?;
        Ok((f, jac))
    }

    /// [`Problem::linearize`] into `f` (touches) and `jac` (touches × unknowns).
    pub fn linearize_into(
        &self,
        model: &Model,
        f: &mut DVector<f64>,
        jac: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsError> {
        self.linearize_with(model, f, jac, &mut Scratch::default())
    }

    /// [`Problem::linearize_into`] with reusable scratch space.
    pub(crate) fn linearize_with(
        &self,
        model: &Model,
        f: &mut DVector<f64>,
        jac: &mut DMatrix<f64>,
        scratch: &mut Scratch,
    ) -> Result<(), KinematicsError> {
        let m = self.touches.len();
        self.tips(model, scratch)?;
        // One derivative row per touch: [∂/∂l_i, ∂/∂Δq_i, ∂/∂c_k (x, y, z), −2R].
        let rows = &mut scratch.rows;
        rows.clear();
        for (j, (((fj, t), &tip), q)) in f
            .as_mut_slice()
            .iter_mut()
            .zip(&self.touches)
            .zip(&scratch.tips)
            .zip(&scratch.qm)
            .enumerate()
        {
            let k = t.sphere;
            let c = model.centers[k];
            // f = ‖x − c‖² − R²: ∂f/∂x = 2(x − c), so one gradient row of the tip suffices.
            let row = tip_gradient_row_at(&model.params, q, tip, 2.0 * (tip - c))?;
            let r = model.touch_radius(j, k);
            *fj = (row.tip - c).norm_squared() - r * r;
            let (g, d_rod, d_q) = (row.g, row.d_rod, row.d_q);
            rows.push([
                d_rod[0],
                d_rod[1],
                d_rod[2],
                d_q[0],
                d_q[1],
                d_q[2],
                -g.x,
                -g.y,
                -g.z,
                -2.0 * r,
            ]);
        }
        // Column by column (nalgebra stores columns contiguously). ∂f/∂l_p = −g_z: the tip
        // moves down with the probe length, as the sphere centre moves up. ∂f/∂b_i =
        // (s_ji/2)·∂f/∂q_i.
        for (col, u) in self.unknowns.iter().enumerate() {
            let out = &mut jac.as_mut_slice()[col * m..(col + 1) * m];
            let (slot, sphere) = match *u {
                Unknown::Backlash(i) => {
                    for (j, (v, row)) in out.iter_mut().zip(rows.iter()).enumerate() {
                        let s = model.backlash.bearing.get(j).map_or(0.0, |s| s[i]);
                        *v = 0.5 * s * row[3 + i];
                    }
                    continue;
                }
                Unknown::Rod(i) => (i, None),
                Unknown::Dq(i) => (3 + i, None),
                Unknown::Probe => (8, None),
                Unknown::SphereX(s) => (6, Some(s)),
                Unknown::SphereY(s) => (7, Some(s)),
                Unknown::SphereZ(s) => (8, Some(s)),
                Unknown::Radius(_) => (9, None),
            };
            match sphere {
                None => out
                    .iter_mut()
                    .zip(rows.iter())
                    .for_each(|(v, row)| *v = row[slot]),
                Some(s) => {
                    for ((v, row), t) in out.iter_mut().zip(rows.iter()).zip(&self.touches) {
                        *v = if t.sphere == s { row[slot] } else { 0.0 };
                    }
                }
            }
        }
        Ok(())
    }

    /// ∂f_j/∂q^m (m) for every touch: how encoder noise enters each evaluating equation.
    pub fn noise_gradients(&self, model: &Model) -> Result<Vec<Vector3<f64>>, KinematicsError> {
        self.touches
            .iter()
            .enumerate()
            .map(|(j, t)| {
                let pj = param_jacobian(&model.params, &model.backlash.shifted(j, &t.q))?;
                let e = pj.tip - model.centers[t.sphere];
                Ok(2.0 * pj.d_q.transpose() * e)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::inverse;

    #[test]
    fn jacobian_matches_finite_differences() {
        let params = Params {
            rod: [0.2902, 0.2901, 0.29005],
            dq: [-0.001, 0.0008, 0.0003],
            probe: 0.02,
        };
        let centers = vec![
            Vector3::new(0.0003, -0.1195, 0.2209),
            Vector3::new(0.05, 0.05, 0.15),
        ];
        let bearing: Vec<[f64; 3]> = (0..6)
            .map(|j| {
                [
                    1.0,
                    if j % 2 == 0 { -1.0 } else { 1.0 },
                    if j < 3 { 1.0 } else { -1.0 },
                ]
            })
            .collect();
        let base = Model {
            params,
            centers: centers.clone(),
            radii: vec![0.0137, 0.0137],
            probe_offsets: Vec::new(),
            backlash: Backlash {
                width: [4e-6, 7e-6, 2e-6],
                bearing,
            },
        };
        let mut touches = Vec::new();
        for (k, c) in centers.iter().enumerate() {
            for d in [
                Vector3::new(0.3, 0.1, 0.9),
                Vector3::new(-0.5, 0.2, 0.6),
                Vector3::new(0.1, -0.7, 0.5),
            ] {
                // Off the surface by a few µm, so that the residuals are not zero.
                let tip = c + d.normalize() * 0.013_705;
                touches.push(Touch {
                    q: inverse(&params, &tip).unwrap(),
                    sphere: k,
                    approach: None,
                });
            }
        }
        let unknowns: Vec<Unknown> =
            "l0 l1 l2 dq0 dq1 dq2 lp sphere1.x sphere1.y sphere1.z sphere2.z R b0 b1 b2"
                .split(' ')
                .map(|s| s.parse().unwrap())
                .collect();
        let p = Problem {
            touches,
            unknowns,
            base,
        };
        let theta = p.initial();
        let (f, jac) = p.linearize(&p.model(&theta)).unwrap();
        assert_eq!(f, p.residuals(&p.model(&theta)).unwrap());
        let h = 1e-7;
        for c in 0..theta.len() {
            let mut tp = theta.clone();
            tp[c] += h;
            let mut tm = theta.clone();
            tm[c] -= h;
            let fd = (p.residuals(&p.model(&tp)).unwrap() - p.residuals(&p.model(&tm)).unwrap()) / (2.0 * h);
            let err = (fd - jac.column(c)).amax();
            assert!(err < 1e-9, "column {} ({}): {err:e}", c, p.unknowns[c]);
        }
    }
}
