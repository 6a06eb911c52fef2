//! The `solver` member of a request and what it validates into. One [`Algorithm`] enum is
//! the only list of algorithm names: the request, the OpenAPI document, the command line
//! and the comparison all take their names from it. The request is a tagged union on
//! `algorithm` (`bas` when absent): the settings every algorithm shares ([`SolverCommon`])
//! plus one parameter struct per algorithm, each defined, defaulted, bounded and validated
//! in that solver's own file.

use super::bas::{BasParams, BasRequest};
use super::dls::{DlsParams, DlsRequest};
use super::firefly::{FireflyParams, FireflyRequest};
use super::ga::{GaParams, GaRequest};
use super::population::PopulationParams;
use super::pso::{PsoParams, PsoRequest};
use super::qpso::{QpsoParams, QpsoRequest};
use crate::names::{field_names, variant_name};
use crate::validation::{
    Count, Documented, Limits, Problems, Range, ValidationError, in_json_words, json_pointer,
};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize};
use serde_json::{Map, Value};

/// The per-sample search methods.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema, clap::ValueEnum))]
pub enum Algorithm {
    /// Beetle Antennae Search, the paper's method.
    #[default]
    Bas,
    /// Damped least squares on the position Jacobian, the conventional baseline.
    Dls,
    /// Real-coded genetic algorithm (the paper's comparison).
    Ga,
    /// Particle swarm optimisation (the paper's comparison).
    Pso,
    /// Firefly algorithm (the paper's comparison).
    Firefly,
    /// Quantum-behaved PSO (the paper's comparison).
    Qpso,
}

impl Algorithm {
    /// Every algorithm, in the order listings show them.
    pub const ALL: [Algorithm; 6] = [
        Algorithm::Bas,
        Algorithm::Dls,
        Algorithm::Ga,
        Algorithm::Pso,
        Algorithm::Firefly,
        Algorithm::Qpso,
    ];

    /// The name requests use (`bas`, `dls`, …).
    pub fn name(self) -> &'static str {
        variant_name(&self)
    }

    /// Whether it keeps a population of candidates (GA, PSO, firefly, QPSO).
    pub fn is_population(self) -> bool {
        !matches!(self, Algorithm::Bas | Algorithm::Dls)
    }

    /// Every name, comma-separated, for messages.
    pub fn known() -> String {
        let names: Vec<&str> = Self::ALL.iter().map(|a| a.name()).collect();
        names.join(", ")
    }

    /// The parameters this algorithm takes besides the common ones.
    pub fn parameters(self) -> &'static [&'static str] {
        match self {
            Algorithm::Bas => field_names::<BasRequest>(),
            Algorithm::Dls => field_names::<DlsRequest>(),
            Algorithm::Ga => field_names::<GaRequest>(),
            Algorithm::Pso => field_names::<PsoRequest>(),
            Algorithm::Firefly => field_names::<FireflyRequest>(),
            Algorithm::Qpso => field_names::<QpsoRequest>(),
        }
    }
}

impl std::fmt::Display for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Accept a sample once its error is at most 10 µm.
pub(crate) const DEFAULT_ERROR_BAND_M: f64 = 1e-5;
/// Rounds per sample before taking the best and flagging the sample.
pub(crate) const DEFAULT_MAX_ROUNDS: u64 = 1_000;
/// Range of `error_band` (m).
pub(crate) const ERROR_BAND: Range = Range::positive(1.0);
/// Accept a sample's orientation once its error is at most 1 mrad (0.057°) when the path
/// asks an orientation.
pub(crate) const DEFAULT_ORIENTATION_BAND_RAD: f64 = 1e-3;
/// Range of `orientation_band` (rad).
pub(crate) const ORIENTATION_BAND: Range = Range::positive(std::f64::consts::PI);

/// Settings every algorithm takes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct SolverCommon {
    /// Seed of the ChaCha8 generator; random (and echoed) when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Accept a sample whose error is at most this (m); default 1e-5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_band: Option<f64>,
    /// With an orientation on the path, accept a sample only when its orientation error
    /// is also at most this (rad); default 1e-3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation_band: Option<f64>,
    /// Start each sample from the constant-velocity prediction (default true); false is
    /// the paper's plain Algorithm 1, which starts from the previous sample.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predict: Option<bool>,
    /// Most solver rounds per sample before the best is taken and the sample flagged;
    /// default 1000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_rounds: Option<u64>,
}

/// The parameters of one algorithm, as requested.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum MethodRequest {
    /// `bas`.
    Bas(BasRequest),
    /// `dls`.
    Dls(DlsRequest),
    /// `ga`.
    Ga(GaRequest),
    /// `pso`.
    Pso(PsoRequest),
    /// `firefly`.
    Firefly(FireflyRequest),
    /// `qpso`.
    Qpso(QpsoRequest),
}

impl MethodRequest {
    /// The algorithm these parameters are for.
    pub fn algorithm(&self) -> Algorithm {
        match self {
            MethodRequest::Bas(_) => Algorithm::Bas,
            MethodRequest::Dls(_) => Algorithm::Dls,
            MethodRequest::Ga(_) => Algorithm::Ga,
            MethodRequest::Pso(_) => Algorithm::Pso,
            MethodRequest::Firefly(_) => Algorithm::Firefly,
            MethodRequest::Qpso(_) => Algorithm::Qpso,
        }
    }

    /// The algorithm's parameters, all at their defaults.
    pub fn defaults(algorithm: Algorithm) -> Self {
        match algorithm {
            Algorithm::Bas => MethodRequest::Bas(BasRequest::default()),
            Algorithm::Dls => MethodRequest::Dls(DlsRequest::default()),
            Algorithm::Ga => MethodRequest::Ga(GaRequest::default()),
            Algorithm::Pso => MethodRequest::Pso(PsoRequest::default()),
            Algorithm::Firefly => MethodRequest::Firefly(FireflyRequest::default()),
            Algorithm::Qpso => MethodRequest::Qpso(QpsoRequest::default()),
        }
    }

    /// Parses an object holding only this algorithm's parameters; the error carries the
    /// pointer (relative to the solver object) of the first badly typed one.
    fn parse(algorithm: Algorithm, params: Value) -> Result<Self, ValidationError> {
        fn typed<T: DeserializeOwned>(v: Value) -> Result<T, ValidationError> {
            serde_path_to_error::deserialize(v).map_err(|e| {
                ValidationError::one(
                    json_pointer(e.path()),
                    in_json_words(&e.inner().to_string()),
                )
            })
        }
        Ok(match algorithm {
            Algorithm::Bas => MethodRequest::Bas(typed(params)?),
            Algorithm::Dls => MethodRequest::Dls(typed(params)?),
            Algorithm::Ga => MethodRequest::Ga(typed(params)?),
            Algorithm::Pso => MethodRequest::Pso(typed(params)?),
            Algorithm::Firefly => MethodRequest::Firefly(typed(params)?),
            Algorithm::Qpso => MethodRequest::Qpso(typed(params)?),
        })
    }
}

/// The `solver` member of a plan request: `{ "algorithm": …, <common>, <parameters> }`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolverRequest {
    /// Which algorithm (`bas` when the request names none).
    pub algorithm: Algorithm,
    /// Seed, band, prediction and round cap.
    #[serde(flatten)]
    pub common: SolverCommon,
    /// The algorithm's own parameters.
    #[serde(flatten)]
    pub method: MethodRequest,
}

impl Default for SolverRequest {
    fn default() -> Self {
        Self::of(Algorithm::Bas)
    }
}

impl SolverRequest {
    /// `algorithm` with every setting at its default.
    pub fn of(algorithm: Algorithm) -> Self {
        Self {
            algorithm,
            common: SolverCommon::default(),
            method: MethodRequest::defaults(algorithm),
        }
    }

    /// Reads a solver object, reporting every problem with its pointer relative to the
    /// object: an unknown algorithm, a parameter of another algorithm or of none (each
    /// naming the algorithm's own parameters), and badly typed values.
    pub fn from_object(value: &Value) -> Result<Self, ValidationError> {
        let Some(object) = value.as_object() else {
            return Err(ValidationError::one(
                "",
                format!("must be an object, got {}", json_kind(value)),
            ));
        };
        let mut p = Problems::default();
        let algorithm = match object.get("algorithm") {
            None => Algorithm::Bas,
            Some(a) => match Algorithm::deserialize(a) {
                Ok(a) => a,
                Err(_) => {
                    let given = a
                        .as_str()
                        .map_or_else(|| a.to_string(), |s| format!("'{s}'"));
                    return Err(ValidationError::one(
                        "/algorithm",
                        format!("unknown algorithm {given}; known: {}", Algorithm::known()),
                    ));
                }
            },
        };
        let common_names = field_names::<SolverCommon>();
        let own = algorithm.parameters();
        let (mut common, mut params) = (Map::new(), Map::new());
        for (key, v) in object {
            if key == "algorithm" {
                continue;
            }
            if common_names.contains(&key.as_str()) {
                common.insert(key.clone(), v.clone());
            } else if own.contains(&key.as_str()) {
                params.insert(key.clone(), v.clone());
            } else {
                let whose = if Algorithm::ALL
                    .iter()
                    .any(|a| a.parameters().contains(&key.as_str()))
                {
                    format!("is not a parameter of algorithm '{algorithm}'")
                } else {
                    format!("unknown field `{key}`; not a parameter of algorithm '{algorithm}'")
                };
                p.push(
                    format!("/{key}"),
                    format!("{whose} (its parameters: {})", own.join(", ")),
                );
            }
        }
        let common = serde_path_to_error::deserialize::<_, SolverCommon>(Value::Object(common))
            .map_err(|e| {
                p.push(
                    json_pointer(e.path()),
                    in_json_words(&e.inner().to_string()),
                );
            })
            .ok();
        let method = MethodRequest::parse(algorithm, Value::Object(params))
            .map_err(|e| p.absorb("", e))
            .ok();
        p.finish()?;
        match (common, method) {
            (Some(common), Some(method)) => Ok(Self {
                algorithm,
                common,
                method,
            }),
            _ => Err(ValidationError::one("", "invalid solver")),
        }
    }

    /// Checks every setting against its range and the server's caps; pointers are under
    /// `/solver`.
    pub(crate) fn validate(
        &self,
        p: &mut Problems,
        limits: &Limits,
    ) -> Option<(AcceptRule, SolverSettings)> {
        let c = &self.common;
        let band = p.within(
            "/solver/error_band",
            c.error_band.unwrap_or(DEFAULT_ERROR_BAND_M),
            ERROR_BAND,
        );
        let orientation_band = p.within(
            "/solver/orientation_band",
            c.orientation_band.unwrap_or(DEFAULT_ORIENTATION_BAND_RAD),
            ORIENTATION_BAND,
        );
        let rounds = p.count(
            "/solver/max_rounds",
            c.max_rounds.unwrap_or(DEFAULT_MAX_ROUNDS),
            Count::new(1, limits.max_rounds),
        );
        let mut sub = Problems::default();
        let settings = match &self.method {
            MethodRequest::Bas(r) => r.validate(&mut sub, limits).map(SolverSettings::Bas),
            MethodRequest::Dls(r) => r.validate(&mut sub, limits, band).map(SolverSettings::Dls),
            MethodRequest::Ga(r) => r
                .validate(&mut sub, limits)
                .map(|(s, m)| SolverSettings::Ga(s, m)),
            MethodRequest::Pso(r) => r
                .validate(&mut sub, limits)
                .map(|(s, m)| SolverSettings::Pso(s, m)),
            MethodRequest::Firefly(r) => r
                .validate(&mut sub, limits)
                .map(|(s, m)| SolverSettings::Firefly(s, m)),
            MethodRequest::Qpso(r) => r
                .validate(&mut sub, limits)
                .map(|(s, m)| SolverSettings::Qpso(s, m)),
        };
        if let Err(e) = sub.finish() {
            p.absorb("/solver", e);
        }
        Some((
            AcceptRule {
                error_band: band?,
                orientation_band: orientation_band?,
                max_rounds: rounds? as u32,
                budget: None,
            },
            settings?,
        ))
    }
}

impl<'de> Deserialize<'de> for SolverRequest {
    /// Through [`SolverRequest::from_object`]; a caller wanting every problem with its
    /// exact pointer calls that directly.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let value = Value::deserialize(d)?;
        Self::from_object(&value).map_err(serde::de::Error::custom)
    }
}

/// `string "x"`, `number 3`, … as serde words a value it did not expect.
fn json_kind(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => format!("the number {n}"),
        Value::String(s) => format!("the string {s:?}"),
        Value::Array(_) => "an array".into(),
        Value::Object(_) => "an object".into(),
    }
}

/// The documented bounds of the common settings and of every algorithm's parameters.
pub(crate) fn documented(limits: &Limits) -> Vec<Documented> {
    let mut out = vec![
        Documented::number("SolverCommon", "error_band", ERROR_BAND),
        Documented::number("SolverCommon", "orientation_band", ORIENTATION_BAND),
        Documented::count(
            "SolverCommon",
            "max_rounds",
            Count::new(1, limits.max_rounds),
        ),
    ];
    out.extend(super::redundancy::documented());
    out.extend(super::bas::documented(limits));
    out.extend(super::dls::documented(limits));
    out.extend(super::population::documented(limits));
    out.extend(super::ga::documented());
    out.extend(super::pso::documented());
    out.extend(super::firefly::documented());
    out.extend(super::qpso::documented());
    out
}

/// A validated solver choice with its parameters.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum SolverSettings {
    /// Beetle Antennae Search.
    Bas(BasParams),
    /// Damped least squares.
    Dls(DlsParams),
    /// Genetic algorithm.
    Ga(PopulationParams, GaParams),
    /// Particle swarm.
    Pso(PopulationParams, PsoParams),
    /// Firefly.
    Firefly(PopulationParams, FireflyParams),
    /// Quantum-behaved PSO.
    Qpso(PopulationParams, QpsoParams),
}

impl SolverSettings {
    /// The algorithm.
    pub(crate) fn algorithm(&self) -> Algorithm {
        match self {
            SolverSettings::Bas(_) => Algorithm::Bas,
            SolverSettings::Dls(_) => Algorithm::Dls,
            SolverSettings::Ga(..) => Algorithm::Ga,
            SolverSettings::Pso(..) => Algorithm::Pso,
            SolverSettings::Firefly(..) => Algorithm::Firefly,
            SolverSettings::Qpso(..) => Algorithm::Qpso,
        }
    }

    /// Follows a new error band where a method's settings derive from it (DLS stops
    /// iterating at a fraction of the band).
    pub(crate) fn set_band(&mut self, band: f64) {
        if let SolverSettings::Dls(p) = self {
            p.set_band(band);
        }
    }

    /// The population size settings of a population method.
    pub(crate) fn population_mut(&mut self) -> Option<&mut PopulationParams> {
        match self {
            SolverSettings::Bas(_) | SolverSettings::Dls(_) => None,
            SolverSettings::Ga(p, _)
            | SolverSettings::Pso(p, _)
            | SolverSettings::Firefly(p, _)
            | SolverSettings::Qpso(p, _) => Some(p),
        }
    }
}

/// When the plan loop accepts a sample (Algorithm 1, line 16) and when it gives up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AcceptRule {
    /// Accept when the position error is at most this (m).
    pub error_band: f64,
    /// With an orientation target, accept only when its error is also at most this (rad).
    pub orientation_band: f64,
    /// Rounds per sample before the best point is taken and the sample flagged.
    pub max_rounds: u32,
    /// Spend exactly this much per sample instead of stopping at the band (the paper's
    /// equal-budget comparison); the rounds are still capped by `max_rounds`.
    pub budget: Option<Budget>,
}

/// A per-sample budget for equal-budget comparisons.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Budget {
    /// At least this many forward-kinematics evaluations (whole rounds: the last round
    /// may pass it).
    Evaluations(u64),
    /// Rounds until this much wall time has passed at the sample.
    Time(std::time::Duration),
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn errors(v: Value) -> Vec<(String, String)> {
        SolverRequest::from_object(&v)
            .expect_err("invalid")
            .errors
            .into_iter()
            .map(|e| (e.pointer, e.message))
            .collect()
    }

    #[test]
    fn names_and_parameters_come_from_the_types() {
        assert_eq!(Algorithm::known(), "bas, dls, ga, pso, firefly, qpso");
        assert_eq!(
            Algorithm::Bas.parameters(),
            ["c1", "c2", "explorations", "directions"]
        );
        assert_eq!(Algorithm::Dls.parameters(), ["damping", "iterations"]);
        let r = SolverRequest::from_object(&json!({})).expect("defaults");
        assert_eq!(r, SolverRequest::default());
        let r = SolverRequest::from_object(&json!({"algorithm": "pso", "seed": 3, "inertia": 0.5}))
            .expect("valid");
        assert_eq!(r.algorithm, Algorithm::Pso);
        assert_eq!(r.common.seed, Some(3));
        assert_eq!(
            serde_json::to_value(&r).expect("json"),
            json!({"algorithm": "pso", "seed": 3, "inertia": 0.5})
        );
    }

    #[test]
    fn every_foreign_unknown_or_mistyped_parameter_is_named() {
        let e = errors(json!({"algorithm": "dls", "c1": 1, "zeta": 2, "damping": "x", "seed": -1}));
        let mut pointers: Vec<&str> = e.iter().map(|(p, _)| p.as_str()).collect();
        pointers.sort_unstable();
        assert_eq!(pointers, ["/c1", "/damping", "/seed", "/zeta"]);
        assert!(e.iter().any(|(p, m)| p == "/c1" && m.contains("is not a parameter of algorithm 'dls' (its parameters: damping, iterations)")), "{e:?}");
        assert!(
            e.iter()
                .any(|(p, m)| p == "/zeta" && m.contains("unknown field `zeta`")),
            "{e:?}"
        );
        assert!(e.iter().any(|(p, _)| p == "/damping"), "{e:?}");
        assert!(e.iter().any(|(p, _)| p == "/seed"), "{e:?}");
        let e = errors(json!({"algorithm": "annealing"}));
        assert_eq!(e[0].0, "/algorithm");
        assert!(
            e[0].1.contains("known: bas, dls, ga, pso, firefly, qpso"),
            "{e:?}"
        );
    }
}
