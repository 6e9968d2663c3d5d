use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::stats::{Statistics, pinv_solve};
use super::{Model, Problem, Unknown};

/// Solver settings only; the state of a run lives in [`solve`]'s loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolverSettings {
    /// Stop, not converged, after this many iterations.
    pub max_iterations: usize,
    /// Converged when an accepted step satisfies `‖δ‖ ≤ tol·(tol + ‖θ‖)` (relative, on m).
    pub step_tolerance: f64,
    /// Converged when `‖Jᵀf‖ ≤ tol·‖J‖_F·‖f‖` (the residual is orthogonal to the model's
    /// tangent space, the first-order optimality of least squares).
    pub gradient_tolerance: f64,
    /// A Gauss-Newton step that does not lower the cost and is below `floor_tolerance·‖θ‖`, or
    /// whose predicted reduction `‖Jδ‖²` is below `cost_tolerance·‖f‖²`, means the minimum is
    /// reached to rounding (converged).
    pub floor_tolerance: f64,
    /// See `floor_tolerance`.
    pub cost_tolerance: f64,
    /// Singular values of J below `rank_tolerance·σ_max` count as zero: the pseudo-inverse step
    /// is truncated there and the unknown set is reported as not identifiable.
    pub rank_tolerance: f64,
    /// How many times the Levenberg-Marquardt damping may be raised (×10 each) in one
    /// iteration before the solver gives up for lack of descent.
    pub max_damping_raises: usize,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            step_tolerance: 1e-10,
            floor_tolerance: 1e-8,
            cost_tolerance: 1e-10,
            gradient_tolerance: 1e-13,
            rank_tolerance: 1e-9,
            max_damping_raises: 30,
        }
    }
}

/// Which step an iteration took.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StepKind {
    /// The starting point (iteration 0).
    Start,
    /// The paper's step `δ = −J# f` (eq. 10), by SVD.
    GaussNewton,
    /// The damped step `(JᵀJ + λ·diag(JᵀJ)) δ = −Jᵀf`, taken when Gauss-Newton did not descend.
    LevenbergMarquardt {
        /// The damping factor λ that gave descent.
        lambda: f64,
    },
}

/// Why the solver stopped. Stopping is data, not an error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum TerminationReason {
    /// The accepted step fell below the step tolerance.
    StepTolerance,
    /// First-order optimality reached (gradient tolerance).
    GradientTolerance,
    /// No damped step decreased the cost, and the undamped step was already negligible: the
    /// minimum is reached to rounding.
    RoundingFloor,
    /// No step decreased the cost although the optimality conditions do not hold.
    NoDescent,
    /// The iteration limit was reached.
    MaxIterations,
    /// The kinematic model could not be evaluated at the starting values.
    ModelFailure {
        /// What failed.
        message: String,
    },
}

impl TerminationReason {
    /// Whether this reason means a converged fit.
    #[must_use]
    pub fn was_successful(&self) -> bool {
        matches!(
            self,
            Self::StepTolerance | Self::GradientTolerance | Self::RoundingFloor
        )
    }
}

/// What an observer sees at every iteration.
#[derive(Debug, Clone, Copy)]
pub struct IterState<'a> {
    /// Iteration number; 0 is the starting point.
    pub iteration: usize,
    /// The unknowns' names, in the order of `theta`.
    pub unknowns: &'a [Unknown],
    /// The current parameter vector (m).
    pub theta: &'a DVector<f64>,
    /// RMS of the evaluating equations (m²).
    pub residual_rms: f64,
    /// The step that led here.
    pub step: StepKind,
}

/// Observer of an identification run (argmin-style); `()` observes nothing.
pub trait IdentifyObserver {
    /// Called at the start (iteration 0) and after every accepted step.
    fn observe_iter(&mut self, _state: &IterState<'_>) {}
    /// Called once at the end.
    fn observe_final(&mut self, _result: &Identification) {}
}

impl IdentifyObserver for () {}

/// The outcome of one identification run.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The unknowns, in the order of the vectors below.
    pub unknowns: Vec<Unknown>,
    /// Starting values (m).
    pub initial: DVector<f64>,
    /// Estimates (m); the starting values when the model failed at the start.
    pub estimate: DVector<f64>,
    /// The full model at the estimate.
    pub model: Model,
    /// Accepted iterations.
    pub iterations: usize,
    /// Why the solver stopped.
    pub termination: TerminationReason,
    /// RMS of the evaluating equations at the estimate (m²), when evaluable.
    pub residual_rms: Option<f64>,
    /// Residual RMS after each accepted iteration, starting with iteration 0 (m²).
    pub history: Vec<f64>,
    /// Identifiability and uncertainty at the estimate, when the model could be linearised.
    pub statistics: Option<Statistics>,
    /// Final residuals (m²).
    pub residuals: Option<DVector<f64>>,
    /// Final Jacobian (m).
    pub jacobian: Option<DMatrix<f64>>,
}

impl Identification {
    /// Converged by one of the documented stopping rules.
    #[must_use]
    pub fn converged(&self) -> bool {
        self.termination.was_successful()
    }
}

fn rms(f: &DVector<f64>) -> f64 {
    if f.is_empty() {
        0.0
    } else {
        (f.norm_squared() / f.len() as f64).sqrt()
    }
}

/// Run Gauss-Newton with the pseudo-inverse step (eq. 10) and a Levenberg-Marquardt fallback.
///
/// Stopping rules, checked in this order every iteration:
/// 1. gradient: `‖Jᵀf‖ ≤ gradient_tolerance·‖J‖_F·‖f‖` → converged;
/// 2. the Gauss-Newton step `δ = −J# f` is tried; if it does not lower `‖f‖²`, damped steps
///    with λ = 1e-3, 1e-2, … (relative to `diag(JᵀJ)`) are tried; if the undamped step was
///    already below `floor_tolerance` (relative), or its predicted cost reduction below
///    `cost_tolerance` (relative), and it did not descend, the minimum is reached to rounding
///    (converged); if no damped step descends either, the solver stops, not
///    converged (no descent);
/// 3. an accepted step, or the next Gauss-Newton step, with
///    `‖δ‖ ≤ step_tolerance·(step_tolerance + ‖θ‖)` → converged;
/// 4. `max_iterations` accepted steps → not converged.
pub fn solve(
    problem: &Problem,
    settings: &SolverSettings,
    observer: &mut dyn IdentifyObserver,
) -> Identification {
    let unknowns = problem.unknowns.clone();
    let initial = problem.initial();
    let mut theta = initial.clone();
    let finish = |theta: DVector<f64>,
                  iterations,
                  termination,
                  history: Vec<f64>,
                  lin: Option<(DVector<f64>, DMatrix<f64>)>,
                  observer: &mut dyn IdentifyObserver| {
        let model = problem.model(&theta);
        let statistics = lin
            .as_ref()
            .map(|(f, j)| Statistics::new(j, f, &unknowns, settings.rank_tolerance));
        let (residuals, jacobian) = match lin {
            Some((f, j)) => (Some(f), Some(j)),
            None => (None, None),
        };
        let result = Identification {
            unknowns: unknowns.clone(),
            initial: initial.clone(),
            estimate: theta,
            model,
            iterations,
            termination,
            residual_rms: residuals.as_ref().map(rms),
            history,
            statistics,
            residuals,
            jacobian,
        };
        observer.observe_final(&result);
        result
    };

    let (mut f, mut jac) = match problem.linearize(&problem.model(&theta)) {
        Ok(v) => v,
        Err(e) => {
            let reason = TerminationReason::ModelFailure {
                message: e.to_string(),
            };
            return finish(theta, 0, reason, Vec::new(), None, observer);
        }
    };
    let mut history = vec![rms(&f)];
    observer.observe_iter(&IterState {
        iteration: 0,
        unknowns: &unknowns,
        theta: &theta,
        residual_rms: history[0],
        step: StepKind::Start,
    });
    let mut iterations = 0;
    let termination = loop {
        if iterations >= settings.max_iterations {
            break TerminationReason::MaxIterations;
        }
        let grad = jac.transpose() * &f;
        if grad.norm() <= settings.gradient_tolerance * jac.norm() * f.norm() {
            break TerminationReason::GradientTolerance;
        }
        let cost = f.norm_squared();
        let gn = pinv_solve(&jac, &(-&f), settings.rank_tolerance);
        if iterations > 0 && gn.norm() <= settings.step_tolerance * (settings.step_tolerance + theta.norm()) {
            // The next step would be below the tolerance: the estimate is already at the
            // Gauss-Newton fixed point to within it (and J is current for the statistics).
            break TerminationReason::StepTolerance;
        }
        let try_step = |delta: &DVector<f64>| -> Option<(DVector<f64>, f64)> {
            let t = &theta + delta;
            let r = problem.residuals(&problem.model(&t)).ok()?;
            let c = r.norm_squared();
            (c.is_finite() && c < cost).then_some((t, c))
        };
        let mut accepted = try_step(&gn).map(|(t, _)| (t, gn.clone(), StepKind::GaussNewton));
        let floor = settings.floor_tolerance * (settings.step_tolerance + theta.norm());
        let predicted = (&jac * &gn).norm_squared();
        if accepted.is_none() && (gn.norm() <= floor || predicted <= settings.cost_tolerance * cost) {
            // The undamped step is negligible and rounding prevents descent: at the minimum.
            break TerminationReason::RoundingFloor;
        }
        if accepted.is_none() {
            // Levenberg-Marquardt: [J; sqrt(λ·D)] δ = [−f; 0], D = diag(JᵀJ) (Marquardt scaling).
            let n = jac.ncols();
            let d: Vec<f64> = (0..n)
                .map(|c| jac.column(c).norm_squared().max(f64::MIN_POSITIVE))
                .collect();
            let mut lambda = 1e-3;
            for _ in 0..settings.max_damping_raises {
                let mut a = DMatrix::zeros(jac.nrows() + n, n);
                a.view_mut((0, 0), (jac.nrows(), n)).copy_from(&jac);
                for (c, dc) in d.iter().enumerate() {
                    a[(jac.nrows() + c, c)] = (lambda * dc).sqrt();
                }
                let mut b = DVector::zeros(jac.nrows() + n);
                b.rows_mut(0, jac.nrows()).copy_from(&(-&f));
                let delta = pinv_solve(&a, &b, settings.rank_tolerance);
                if let Some((t, _)) = try_step(&delta) {
                    accepted = Some((t, delta, StepKind::LevenbergMarquardt { lambda }));
                    break;
                }
                lambda *= 10.0;
            }
        }
        let Some((new_theta, delta, step)) = accepted else {
            break TerminationReason::NoDescent;
        };
        match problem.linearize(&problem.model(&new_theta)) {
            Ok((nf, nj)) => {
                f = nf;
                jac = nj;
            }
            Err(_) => break TerminationReason::NoDescent,
        }
        theta = new_theta;
        iterations += 1;
        history.push(rms(&f));
        observer.observe_iter(&IterState {
            iteration: iterations,
            unknowns: &unknowns,
            theta: &theta,
            residual_rms: rms(&f),
            step,
        });
        if delta.norm() <= settings.step_tolerance * (settings.step_tolerance + theta.norm()) {
            break TerminationReason::StepTolerance;
        }
    };
    finish(theta, iterations, termination, history, Some((f, jac)), observer)
}
