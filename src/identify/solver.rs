use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::lsq::Factor;
use super::problem::Scratch;
use super::stats::Statistics;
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
    /// The paper's step `δ = −J# f` (eq. 10), by QR (SVD on rank deficiency).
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
    /// No touch to identify from (a probing run whose every point was refused or missed).
    TooFewTouches {
        /// Touches given.
        touches: usize,
        /// Unknowns asked for.
        unknowns: usize,
    },
    /// The kinematic model could not be evaluated at the starting values (or gave non-finite
    /// residuals there).
    ModelFailure {
        /// What failed.
        message: String,
    },
    /// A decomposition (the SVD of the step or of the statistics) did not converge: the
    /// estimate is kept, but neither it nor its uncertainty can be trusted.
    NumericalFailure {
        /// What failed.
        message: String,
    },
}

impl std::fmt::Display for TerminationReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::StepTolerance => write!(f, "converged (step below the tolerance)"),
            Self::GradientTolerance => write!(f, "converged (gradient below the tolerance)"),
            Self::RoundingFloor => write!(f, "converged (minimum reached to rounding)"),
            Self::NoDescent => write!(
                f,
                "no step lowers the cost, yet the optimality conditions do not hold"
            ),
            Self::MaxIterations => write!(f, "the iteration limit was reached"),
            Self::TooFewTouches { touches, unknowns } => {
                write!(
                    f,
                    "{touches} touch(es) for {unknowns} unknowns: nothing to identify"
                )
            }
            Self::ModelFailure { message } => write!(f, "the model cannot be evaluated: {message}"),
            Self::NumericalFailure { message } => write!(f, "a decomposition failed: {message}"),
        }
    }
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

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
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
/// Every iteration factors the Jacobian once (Householder QR, `J = QR`); the step, the
/// gradient `Jᵀf = RᵀQᵀf`, the predicted reduction `‖Jδ‖² = ‖Rδ‖²`, the damped steps and the
/// final statistics all come from the small factor R.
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
    let (m, n) = (problem.touches.len(), unknowns.len());
    // A solve that stops before its first iteration keeps `theta` and the reason only.
    let stopped = |theta: DVector<f64>, termination, observer: &mut dyn IdentifyObserver| {
        let result = Identification {
            unknowns: unknowns.clone(),
            initial: theta.clone(),
            estimate: theta,
            model: problem.base.clone(),
            iterations: 0,
            termination,
            residual_rms: None,
            history: Vec::new(),
            statistics: None,
            residuals: None,
            jacobian: None,
        };
        observer.observe_final(&result);
        result
    };
    if let Err(message) = problem.check_start(&problem.base) {
        // Not even the starting values can be read: nothing to keep but the reason.
        return stopped(
            DVector::zeros(n),
            TerminationReason::ModelFailure { message },
            observer,
        );
    }
    // With no touch there is nothing to solve (with some, but fewer than the unknowns, the
    // solve runs and its statistics name what the touches cannot see).
    if m == 0 && n > 0 {
        let termination = TerminationReason::TooFewTouches {
            touches: m,
            unknowns: n,
        };
        return stopped(problem.initial(), termination, observer);
    }
    let initial = problem.initial();
    let mut theta = initial.clone();
    let finish = |theta: DVector<f64>,
                  iterations,
                  termination,
                  history: Vec<f64>,
                  lin: Option<(DVector<f64>, DMatrix<f64>, Option<Factor>)>,
                  observer: &mut dyn IdentifyObserver| {
        let model = problem.model(&theta);
        let mut termination = termination;
        let (residuals, jacobian, statistics) = match lin {
            Some((f, j, factor)) => {
                let factor = factor.unwrap_or_else(|| Factor::new(&j, &f));
                let ssr = f.norm_squared();
                let stats =
                    match Statistics::from_factor(&factor.r, m, ssr, &unknowns, settings.rank_tolerance) {
                        Ok(s) => Some(s),
                        Err(e) => {
                            termination = TerminationReason::NumericalFailure {
                                message: format!("statistics at the estimate: {e}"),
                            };
                            None
                        }
                    };
                (Some(f), Some(j), stats)
            }
            None => (None, None, None),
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

    // The current point (model, f, J) and scratch space for trial points, swapped on acceptance.
    let mut model = problem.model(&theta);
    let mut f = DVector::zeros(m);
    let mut jac = DMatrix::zeros(m, n);
    // Reused scratch: of the linearisations and the working copy of a QR.
    let mut scratch = Scratch::default();
    let mut work = Vec::with_capacity(m * n);
    if let Err(e) = problem.linearize_with(&model, &mut f, &mut jac, &mut scratch) {
        let reason = TerminationReason::ModelFailure {
            message: e.to_string(),
        };
        return finish(theta, 0, reason, Vec::new(), None, observer);
    }
    if !(all_finite(f.as_slice()) && all_finite(jac.as_slice())) {
        let reason = TerminationReason::ModelFailure {
            message: "the evaluating equations are not finite at the starting values (a starting value far outside the machine?)".into(),
        };
        return finish(theta, 0, reason, Vec::new(), None, observer);
    }
    let mut trial = model.clone();
    let mut trial_f = DVector::zeros(m);
    let mut trial_jac = DMatrix::zeros(m, n);
    let mut history = vec![rms(&f)];
    observer.observe_iter(&IterState {
        iteration: 0,
        unknowns: &unknowns,
        theta: &theta,
        residual_rms: history[0],
        step: StepKind::Start,
    });
    let small_step = |delta: &DVector<f64>, theta: &DVector<f64>| {
        delta.norm() <= settings.step_tolerance * (settings.step_tolerance + theta.norm())
    };
    let mut iterations = 0;
    let mut factor = None;
    let termination = loop {
        if iterations >= settings.max_iterations {
            break TerminationReason::MaxIterations;
        }
        let fac = factor.insert(Factor::with_workspace(&jac, &f, &mut work));
        // ‖J‖_F = ‖R‖_F and Jᵀf = RᵀQᵀf.
        if fac.at_b().norm() <= settings.gradient_tolerance * fac.r.norm() * f.norm() {
            break TerminationReason::GradientTolerance;
        }
        let cost = f.norm_squared();
        let gn = match fac.solve(settings.rank_tolerance) {
            Ok(step) => -step,
            Err(e) => {
                break TerminationReason::NumericalFailure {
                    message: format!("Gauss-Newton step: {e}"),
                };
            }
        };
        if iterations > 0 && small_step(&gn, &theta) {
            // The next step would be below the tolerance: the estimate is already at the
            // Gauss-Newton fixed point to within it (and J is current for the statistics).
            break TerminationReason::StepTolerance;
        }
        // The Gauss-Newton trial is linearised at once: it is accepted far more often than not.
        let mut accepted = None;
        let t = &theta + &gn;
        problem.update_model(&mut trial, &t);
        if problem
            .linearize_with(&trial, &mut trial_f, &mut trial_jac, &mut scratch)
            .is_ok()
            && all_finite(trial_jac.as_slice())
        {
            let c = trial_f.norm_squared();
            if c.is_finite() && c < cost {
                accepted = Some((t, gn.clone(), StepKind::GaussNewton));
            }
        }
        let floor = settings.floor_tolerance * (settings.step_tolerance + theta.norm());
        if accepted.is_none()
            && (gn.norm() <= floor || fac.image_norm2(&gn) <= settings.cost_tolerance * cost)
        {
            // The undamped step is negligible and rounding prevents descent: at the minimum.
            break TerminationReason::RoundingFloor;
        }
        if accepted.is_none() {
            // Levenberg-Marquardt: [J; sqrt(λ·D)] δ = [−f; 0], D = diag(JᵀJ) (Marquardt
            // scaling), from the factor: diag(JᵀJ) = diag(RᵀR).
            let d: Vec<f64> = (0..n)
                .map(|c| fac.r.column(c).norm_squared().max(f64::MIN_POSITIVE))
                .collect();
            let mut lambda = 1e-3;
            let mut failure = None;
            for _ in 0..settings.max_damping_raises {
                let damping: Vec<f64> = d.iter().map(|dc| lambda * dc).collect();
                let delta = match fac.solve_damped(&damping, settings.rank_tolerance) {
                    Ok(step) => -step,
                    Err(e) => {
                        failure = Some(e);
                        break;
                    }
                };
                let t = &theta + &delta;
                problem.update_model(&mut trial, &t);
                if problem.residuals_with(&trial, &mut trial_f, &mut scratch).is_ok() {
                    let c = trial_f.norm_squared();
                    if c.is_finite() && c < cost {
                        accepted = Some((t, delta, StepKind::LevenbergMarquardt { lambda }));
                        break;
                    }
                }
                lambda *= 10.0;
            }
            if let Some(e) = failure {
                break TerminationReason::NumericalFailure {
                    message: format!("damped step: {e}"),
                };
            }
            if accepted.is_some()
                && (problem
                    .linearize_with(&trial, &mut trial_f, &mut trial_jac, &mut scratch)
                    .is_err()
                    || !all_finite(trial_jac.as_slice()))
            {
                break TerminationReason::NoDescent;
            }
        }
        let Some((new_theta, delta, step)) = accepted else {
            break TerminationReason::NoDescent;
        };
        std::mem::swap(&mut model, &mut trial);
        std::mem::swap(&mut f, &mut trial_f);
        std::mem::swap(&mut jac, &mut trial_jac);
        factor = None;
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
        if small_step(&delta, &theta) {
            break TerminationReason::StepTolerance;
        }
    };
    finish(
        theta,
        iterations,
        termination,
        history,
        Some((f, jac, factor)),
        observer,
    )
}
