//! What is asked: a robot, a desired path `p_d(t)` sampled every `Ts` over `T`, a
//! velocity-limit profile φ(t), an optional workspace box, a start configuration and a
//! solver. [`PlanRequest::validate`] is the one place where input is checked; a [`Task`]
//! cannot hold a bad value, so the planner never re-checks and never panics on input.

mod path;
mod request;
mod velocity;
mod workspace;

pub use path::Path;
pub(crate) use request::json_pointer;
pub use request::{
    CircleRequest, LineRequest, PathRequest, PlanRequest, PolylineRequest, RobotRef,
    SamplesRequest, SolverRequest, VelocityLimitRequest, WorkspaceRequest,
};
pub use velocity::VelocityProfile;
pub use workspace::Workspace;

use crate::robot::{Robot, RobotLibrary};
use crate::solve::{
    AcceptRule, BasParams, DlsParams, FireflyParams, GaParams, PopulationMethod, PopulationParams,
    PsoParams, QpsoParams, SolverSettings,
};
use crate::validation::{Problems, ValidationError};
use nalgebra::Vector3;
use rand::Rng as _;
use std::sync::Arc;

/// Largest coordinate accepted anywhere in a path or workspace (m).
pub const MAX_COORDINATE_M: f64 = 1_000.0;
/// Most vertices in a polyline path.
const MAX_POLYLINE_POINTS: usize = 100_000;
/// Longest duration accepted (s): about 11.5 days.
const MAX_DURATION_S: f64 = 1e6;
/// Shortest sample interval accepted (s).
const MIN_SAMPLE_INTERVAL_S: f64 = 1e-4;
/// Largest velocity-limit parameter accepted (rad/s, or rad/s for ω).
const MAX_RATE: f64 = 1e4;
/// Seeds drawn when the request has none stay below 2^53, so a JavaScript client can
/// echo them back exactly.
const MAX_DRAWN_SEED: u64 = (1 << 53) - 1;

/// Defaults of the solver parameters. They reproduce the paper's two cases (see the
/// tests in `tests/paper_cases.rs`); the README explains each trade-off.
pub mod defaults {
    /// Accept a sample once its error is at most 10 µm.
    pub const ERROR_BAND_M: f64 = 1e-5;
    /// Rounds per sample before taking the best and flagging the sample.
    pub const MAX_ROUNDS: u64 = 1_000;
    /// BAS antenna factor c1 (eq. 12).
    pub const BAS_C1: f64 = 1.0;
    /// BAS step factor c2 (eq. 13); 1 makes the step land on the better antenna.
    pub const BAS_C2: f64 = 1.0;
    /// BAS explorations per round.
    pub const BAS_EXPLORATIONS: u64 = 8;
    /// DLS damping μ (m).
    pub const DLS_DAMPING_M: f64 = 0.01;
    /// DLS iterations per round.
    pub const DLS_ITERATIONS: u64 = 20;
    /// Candidates per generation of GA, PSO, firefly and QPSO.
    pub const POPULATION: u64 = 20;
    /// Generations per round of GA, PSO, firefly and QPSO.
    pub const POPULATION_ITERATIONS: u64 = 10;
    /// GA crossover probability.
    pub const GA_CROSSOVER: f64 = 0.9;
    /// GA per-gene mutation probability.
    pub const GA_MUTATION_RATE: f64 = 0.1;
    /// GA mutation standard deviation (box widths).
    pub const GA_MUTATION_SCALE: f64 = 0.1;
    /// GA elite count.
    pub const GA_ELITE: u64 = 2;
    /// PSO inertia weight (Clerc–Kennedy constriction value).
    pub const PSO_INERTIA: f64 = 0.729;
    /// PSO cognitive and social pulls (Clerc–Kennedy).
    pub const PSO_PULL: f64 = 1.494;
    /// PSO velocity clamp (box widths per generation).
    pub const PSO_MAX_VELOCITY: f64 = 0.2;
    /// Firefly randomisation α (box widths).
    pub const FIREFLY_ALPHA: f64 = 0.2;
    /// Firefly attractiveness at distance 0.
    pub const FIREFLY_BETA0: f64 = 1.0;
    /// Firefly light absorption (per squared box width).
    pub const FIREFLY_GAMMA: f64 = 1.0;
    /// QPSO contraction–expansion coefficient.
    pub const QPSO_CONTRACTION: f64 = 0.75;
}

/// Caps on what one request may ask for; the HTTP layer makes them configurable.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Most samples in one plan.
    pub max_samples: usize,
    /// Highest `solver.max_rounds`.
    pub max_rounds: u64,
    /// Highest `solver.explorations`.
    pub max_explorations: u64,
    /// Highest `solver.iterations`.
    pub max_iterations: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_samples: 1_000_000,
            max_rounds: 10_000,
            max_explorations: 10_000,
            max_iterations: 1_000,
        }
    }
}

/// A validated planning task.
#[derive(Debug, Clone)]
pub struct Task {
    pub(crate) robot: Arc<Robot>,
    pub(crate) path: Path,
    pub(crate) sample_interval: f64,
    pub(crate) samples: usize,
    pub(crate) velocity: VelocityProfile,
    pub(crate) workspace: Option<Workspace>,
    pub(crate) initial_joints: Vec<f64>,
    pub(crate) steady_state_from: f64,
    pub(crate) solver: SolverSettings,
    pub(crate) accept: AcceptRule,
    pub(crate) predict: bool,
    pub(crate) seed: u64,
}

impl Task {
    /// The robot.
    pub fn robot(&self) -> &Arc<Robot> {
        &self.robot
    }
    /// Number of samples, `T/Ts + 1`.
    pub fn samples(&self) -> usize {
        self.samples
    }
    /// Sample interval Ts (s).
    pub fn sample_interval(&self) -> f64 {
        self.sample_interval
    }
    /// The seed in use (given or drawn).
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// The solver settings.
    pub fn solver(&self) -> &SolverSettings {
        &self.solver
    }
    /// Time of sample `k` (s).
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.sample_interval
    }
    /// The same task spending `budget` at every sample instead of stopping at the error
    /// band, with the round cap raised to `max_rounds` (for equal-budget comparisons).
    pub fn with_budget(&self, budget: crate::solve::Budget, max_rounds: u32) -> Task {
        let mut t = self.clone();
        t.accept.budget = Some(budget);
        t.accept.max_rounds = max_rounds;
        t
    }

    /// The error band (m).
    pub fn error_band(&self) -> f64 {
        self.accept.error_band
    }

    /// The same task with another seed (for repeated runs).
    pub fn with_seed(&self, seed: u64) -> Task {
        Task {
            seed,
            ..self.clone()
        }
    }
}

/// An inline robot, or its problems recorded under `/robot`.
fn inline_robot(p: &mut Problems, robot: Result<Robot, ValidationError>) -> Option<Arc<Robot>> {
    robot.map(Arc::new).map_err(|e| p.absorb("/robot", e)).ok()
}

fn vec3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::from(v)
}

impl PlanRequest {
    /// Checks every field and builds the task, or lists every problem found.
    pub fn validate(
        &self,
        library: &RobotLibrary,
        limits: &Limits,
    ) -> Result<Task, ValidationError> {
        let mut p = Problems::default();
        let robot = match &self.robot {
            RobotRef::Id(id) => library.get(id).or_else(|| {
                p.push(
                    "/robot",
                    format!("unknown robot '{id}'; known: {}", library.ids().join(", ")),
                );
                None
            }),
            RobotRef::Inline(desc) => inline_robot(&mut p, desc.validate()),
            RobotRef::Urdf(urdf) => inline_robot(&mut p, urdf.validate()),
        };
        let timing = validate_timing(&mut p, self.duration, self.sample_interval, limits);
        let path = timing.and_then(|(t, _, n)| validate_path(&mut p, &self.path, t, n));
        let accept_and_solver = validate_solver(&mut p, &self.solver, limits);
        let steady = match (self.steady_state_from, timing) {
            (Some(s), Some((t, _, _))) => p.number("/steady_state_from", s, 0.0, t),
            (None, Some((t, _, _))) => Some(t / 5.0),
            _ => None,
        };
        let workspace = self.workspace.as_ref().and_then(|w| {
            let lo = p.point("/workspace/min", w.min, MAX_COORDINATE_M)?;
            let hi = p.point("/workspace/max", w.max, MAX_COORDINATE_M)?;
            for i in 0..3 {
                if lo[i] >= hi[i] {
                    p.push(
                        format!("/workspace/max/{i}"),
                        format!("must be greater than /workspace/min/{i} ({})", lo[i]),
                    );
                }
            }
            Some(Workspace::new(vec3(lo), vec3(hi)))
        });
        let velocity = robot
            .as_ref()
            .and_then(|r| validate_velocity(&mut p, &self.velocity_limit, r));
        let initial = robot
            .as_ref()
            .and_then(|r| validate_initial(&mut p, self.initial_joints.as_deref(), r));
        if let (Some(r), Some(q), Some(ws)) = (&robot, &initial, &workspace) {
            let pos = r.chain().position(q);
            if !ws.contains(&pos) {
                p.push(
                    if self.initial_joints.is_some() { "/initial_joints" } else { "/workspace" },
                    format!(
                        "the start configuration puts the end-effector at [{:.4}, {:.4}, {:.4}] m, outside the workspace",
                        pos.x, pos.y, pos.z
                    ),
                );
            }
        }
        let complete = (
            robot,
            timing,
            path,
            accept_and_solver,
            steady,
            velocity,
            initial,
        );
        let (
            Some(robot),
            Some((_, ts, n)),
            Some(path),
            Some((accept, solver)),
            Some(steady),
            Some(velocity),
            Some(initial_joints),
        ) = complete
        else {
            // Every `None` above recorded its reason.
            return Err(p
                .finish()
                .err()
                .unwrap_or_else(|| ValidationError::one("", "invalid request")));
        };
        p.finish()?;
        let seed = self
            .solver
            .seed
            .unwrap_or_else(|| rand::rng().random_range(0..=MAX_DRAWN_SEED));
        Ok(Task {
            robot,
            path,
            sample_interval: ts,
            samples: n,
            velocity,
            workspace,
            initial_joints,
            steady_state_from: steady,
            solver,
            accept,
            predict: self.solver.predict.unwrap_or(true),
            seed,
        })
    }
}

/// Duration, interval and sample count: `T/Ts` must be a whole number.
fn validate_timing(
    p: &mut Problems,
    t: f64,
    ts: f64,
    limits: &Limits,
) -> Option<(f64, f64, usize)> {
    let t = p.positive("/duration", t, MAX_DURATION_S);
    let ts = p.number(
        "/sample_interval",
        ts,
        MIN_SAMPLE_INTERVAL_S,
        MAX_DURATION_S,
    );
    let (t, ts) = (t?, ts?);
    let steps = t / ts;
    let whole = steps.round();
    if (steps - whole).abs() > 1e-9 * whole.max(1.0) || whole < 1.0 {
        p.push(
            "/sample_interval",
            format!("must divide the duration ({t} s) into a whole number of steps (got {steps})"),
        );
        return None;
    }
    let n = whole as usize + 1;
    if n > limits.max_samples {
        p.push(
            "/duration",
            format!(
                "gives {n} samples at this sample_interval; the limit is {} samples",
                limits.max_samples
            ),
        );
        return None;
    }
    Some((t, ts, n))
}

fn validate_path(p: &mut Problems, req: &PathRequest, duration: f64, n: usize) -> Option<Path> {
    const M: f64 = MAX_COORDINATE_M;
    match req {
        PathRequest::Circle(CircleRequest {
            center,
            diameter,
            a,
            b,
            period,
        }) => {
            let c = p.point("/path/center", *center, M);
            let d = p.positive("/path/diameter", *diameter, M);
            let av = p.point("/path/a", *a, M);
            let bv = p.point("/path/b", *b, M);
            let period = match period {
                Some(v) => p.positive("/path/period", *v, MAX_DURATION_S),
                None => Some(duration),
            };
            let (av, bv) = (vec3(av?), vec3(bv?));
            let (na, nb) = (av.norm(), bv.norm());
            if na < 1e-12 {
                p.push("/path/a", "must not be the zero vector");
            }
            if nb < 1e-12 {
                p.push("/path/b", "must not be the zero vector");
            }
            if na < 1e-12 || nb < 1e-12 {
                return None;
            }
            let (ua, ub) = (av / na, bv / nb);
            if ua.dot(&ub).abs() > 1e-9 {
                p.push("/path/b", "must be perpendicular to /path/a");
                return None;
            }
            Some(Path::Circle {
                center: vec3(c?),
                radius: d? / 2.0,
                a: ua,
                b: ub,
                period: period?,
            })
        }
        PathRequest::Line(LineRequest { from, to }) => {
            let f = p.point("/path/from", *from, M);
            let t = p.point("/path/to", *to, M);
            Some(Path::Line {
                from: vec3(f?),
                to: vec3(t?),
                duration,
            })
        }
        PathRequest::Polyline(PolylineRequest { points, times }) => {
            if points.is_empty() || points.len() > MAX_POLYLINE_POINTS {
                p.push(
                    "/path/points",
                    format!(
                        "must hold 1 to {MAX_POLYLINE_POINTS} points (got {})",
                        points.len()
                    ),
                );
            }
            if times.len() != points.len() {
                p.push(
                    "/path/times",
                    format!(
                        "must hold one time per point ({}), got {}",
                        points.len(),
                        times.len()
                    ),
                );
            }
            let pts = validate_points(p, points);
            let mut ok = !points.is_empty()
                && points.len() <= MAX_POLYLINE_POINTS
                && times.len() == points.len();
            for (i, &t) in times.iter().enumerate() {
                ok &= p
                    .number(&format!("/path/times/{i}"), t, 0.0, MAX_DURATION_S)
                    .is_some();
                if i > 0 && t.is_finite() && t <= times[i - 1] {
                    p.push(
                        format!("/path/times/{i}"),
                        "must be greater than the previous time",
                    );
                    ok = false;
                }
            }
            let pts = pts.filter(|_| ok)?;
            Some(Path::Polyline {
                points: pts,
                times: times.clone(),
            })
        }
        PathRequest::Samples(SamplesRequest { points }) => {
            if points.len() != n {
                p.push(
                    "/path/points",
                    format!("must hold one target per sample (duration/sample_interval + 1 = {n}), got {}", points.len()),
                );
                return None;
            }
            validate_points(p, points).map(Path::Samples)
        }
    }
}

/// Every point of `/path/points`, or `None` (with the bad ones recorded).
fn validate_points(p: &mut Problems, points: &[[f64; 3]]) -> Option<Vec<Vector3<f64>>> {
    let checked: Vec<_> = points
        .iter()
        .enumerate()
        .map(|(i, pt)| p.point(&format!("/path/points/{i}"), *pt, MAX_COORDINATE_M))
        .collect();
    checked.into_iter().map(|v| v.map(vec3)).collect()
}

/// The parameters each algorithm takes, besides `seed`, `error_band`, `predict` and
/// `max_rounds`. A parameter given for another algorithm is an error, so that a typo or a
/// wrong algorithm name never falls back silently to a default.
pub(crate) const ALGORITHMS: [(&str, &[&str]); 6] = [
    ("bas", &["c1", "c2", "explorations"]),
    ("dls", &["damping", "iterations"]),
    (
        "ga",
        &[
            "population",
            "iterations",
            "crossover_rate",
            "mutation_rate",
            "mutation_scale",
            "elite",
        ],
    ),
    (
        "pso",
        &[
            "population",
            "iterations",
            "inertia",
            "cognitive",
            "social",
            "max_velocity",
        ],
    ),
    (
        "firefly",
        &["population", "iterations", "alpha", "beta0", "gamma"],
    ),
    ("qpso", &["population", "iterations", "contraction"]),
];

/// Most candidates in a population.
const MAX_POPULATION: u64 = 1_000;

fn validate_solver(
    p: &mut Problems,
    s: &SolverRequest,
    limits: &Limits,
) -> Option<(AcceptRule, SolverSettings)> {
    use defaults::*;
    let band = p.positive(
        "/solver/error_band",
        s.error_band.unwrap_or(ERROR_BAND_M),
        1.0,
    );
    let rounds = p.count(
        "/solver/max_rounds",
        s.max_rounds.unwrap_or(MAX_ROUNDS),
        1,
        limits.max_rounds,
    );
    let algorithm = s.algorithm.as_deref().unwrap_or("bas");
    let Some((_, allowed)) = ALGORITHMS.iter().find(|(a, _)| *a == algorithm) else {
        let known: Vec<&str> = ALGORITHMS.iter().map(|(a, _)| *a).collect();
        p.push(
            "/solver/algorithm",
            format!(
                "unknown algorithm '{algorithm}'; known: {}",
                known.join(", ")
            ),
        );
        return None;
    };
    for (name, given) in s.specific_parameters() {
        if given && !allowed.contains(&name) {
            p.push(
                format!("/solver/{name}"),
                format!(
                    "is not a parameter of algorithm '{algorithm}' (its parameters: {})",
                    allowed.join(", ")
                ),
            );
        }
    }
    let mut num = |name: &str, v: Option<f64>, default: f64, min: f64, max: f64| {
        p.number(&format!("/solver/{name}"), v.unwrap_or(default), min, max)
    };
    let settings = match algorithm {
        "bas" => {
            let c1 = p.positive("/solver/c1", s.c1.unwrap_or(BAS_C1), 1e3);
            let c2 = p.positive("/solver/c2", s.c2.unwrap_or(BAS_C2), 1e3);
            let n = p.count(
                "/solver/explorations",
                s.explorations.unwrap_or(BAS_EXPLORATIONS),
                1,
                limits.max_explorations,
            );
            Some(SolverSettings::Bas(BasParams {
                c1: c1?,
                c2: c2?,
                explorations: n? as u32,
            }))
        }
        "dls" => {
            let damping = p.positive("/solver/damping", s.damping.unwrap_or(DLS_DAMPING_M), 10.0);
            let it = p.count(
                "/solver/iterations",
                s.iterations.unwrap_or(DLS_ITERATIONS),
                1,
                limits.max_iterations,
            );
            Some(SolverSettings::Dls(DlsParams {
                damping: damping?,
                iterations: it? as u32,
                tolerance: band? * 0.01,
            }))
        }
        _ => {
            let method = match algorithm {
                "ga" => {
                    let crossover_rate =
                        num("crossover_rate", s.crossover_rate, GA_CROSSOVER, 0.0, 1.0);
                    let mutation_rate =
                        num("mutation_rate", s.mutation_rate, GA_MUTATION_RATE, 0.0, 1.0);
                    let mutation_scale = num(
                        "mutation_scale",
                        s.mutation_scale,
                        GA_MUTATION_SCALE,
                        f64::MIN_POSITIVE,
                        1.0,
                    );
                    Some(PopulationMethod::Ga(GaParams {
                        crossover_rate: crossover_rate?,
                        mutation_rate: mutation_rate?,
                        mutation_scale: mutation_scale?,
                        elite: 0,
                    }))
                }
                "pso" => {
                    let inertia = num("inertia", s.inertia, PSO_INERTIA, 0.0, 2.0);
                    let cognitive = num("cognitive", s.cognitive, PSO_PULL, 0.0, 4.0);
                    let social = num("social", s.social, PSO_PULL, 0.0, 4.0);
                    let max_velocity = num(
                        "max_velocity",
                        s.max_velocity,
                        PSO_MAX_VELOCITY,
                        f64::MIN_POSITIVE,
                        1.0,
                    );
                    Some(PopulationMethod::Pso(PsoParams {
                        inertia: inertia?,
                        cognitive: cognitive?,
                        social: social?,
                        max_velocity: max_velocity?,
                    }))
                }
                "firefly" => {
                    let alpha = num("alpha", s.alpha, FIREFLY_ALPHA, 0.0, 1.0);
                    let beta0 = num("beta0", s.beta0, FIREFLY_BETA0, 0.0, 2.0);
                    let gamma = num("gamma", s.gamma, FIREFLY_GAMMA, 0.0, 1e3);
                    Some(PopulationMethod::Firefly(FireflyParams {
                        alpha: alpha?,
                        beta0: beta0?,
                        gamma: gamma?,
                    }))
                }
                _ => {
                    let contraction = num(
                        "contraction",
                        s.contraction,
                        QPSO_CONTRACTION,
                        f64::MIN_POSITIVE,
                        2.0,
                    );
                    Some(PopulationMethod::Qpso(QpsoParams {
                        contraction: contraction?,
                    }))
                }
            };
            let size = p.count(
                "/solver/population",
                s.population.unwrap_or(POPULATION),
                2,
                MAX_POPULATION,
            );
            let iterations = p.count(
                "/solver/iterations",
                s.iterations.unwrap_or(POPULATION_ITERATIONS),
                1,
                limits.max_iterations,
            );
            let elite = match (method, size) {
                (Some(PopulationMethod::Ga(_)), Some(n)) => {
                    p.count("/solver/elite", s.elite.unwrap_or(GA_ELITE), 0, n - 1)
                }
                _ => Some(0),
            };
            let mut method = method?;
            if let PopulationMethod::Ga(g) = &mut method {
                g.elite = elite? as u32;
            }
            Some(SolverSettings::Population(
                PopulationParams {
                    size: size? as u32,
                    iterations: iterations? as u32,
                },
                method,
            ))
        }
    };
    Some((
        AcceptRule {
            error_band: band?,
            max_rounds: rounds? as u32,
            budget: None,
        },
        settings?,
    ))
}

fn validate_velocity(
    p: &mut Problems,
    v: &VelocityLimitRequest,
    robot: &Robot,
) -> Option<VelocityProfile> {
    let h = p.positive("/velocity_limit/h", v.h, MAX_RATE);
    let w = p.number("/velocity_limit/w", v.w, -MAX_RATE, MAX_RATE);
    let omega = p.number("/velocity_limit/omega", v.omega, -MAX_RATE, MAX_RATE);
    let (h, w, omega) = (h?, w?, omega?);
    // The smallest value φ(t) takes over all t.
    let floor = if omega == 0.0 { h } else { h - w.abs() };
    if floor <= 0.0 {
        p.push(
            "/velocity_limit/h",
            format!(
                "h - |w| must be > 0 so that the limit stays positive at all times (got {floor})"
            ),
        );
    }
    let dof = robot.dof();
    let scale = match &v.scale {
        Some(s) if s.len() != dof => {
            p.push(
                "/velocity_limit/scale",
                format!("must hold one factor per joint ({dof}), got {}", s.len()),
            );
            None
        }
        Some(s) => {
            let ok = s.iter().enumerate().all(|(i, &f)| {
                p.positive(&format!("/velocity_limit/scale/{i}"), f, 1e6)
                    .is_some()
            });
            ok.then(|| s.clone())
        }
        None => Some(vec![1.0; dof]),
    };
    if floor <= 0.0 {
        return None;
    }
    let caps = robot.joints().iter().map(|j| j.max_speed).collect();
    Some(VelocityProfile::new(h, w, omega, scale?, caps))
}

fn validate_initial(p: &mut Problems, q: Option<&[f64]>, robot: &Robot) -> Option<Vec<f64>> {
    let Some(q) = q else {
        return Some(robot.home().to_vec());
    };
    if q.len() != robot.dof() {
        p.push(
            "/initial_joints",
            format!(
                "must hold one angle per joint of '{}' ({}), got {}",
                robot.id(),
                robot.dof(),
                q.len()
            ),
        );
        return None;
    }
    let mut ok = true;
    for (i, (v, j)) in q.iter().zip(robot.joints()).enumerate() {
        ok &= p
            .number(&format!("/initial_joints/{i}"), *v, j.min, j.max)
            .is_some();
    }
    ok.then(|| q.to_vec())
}
