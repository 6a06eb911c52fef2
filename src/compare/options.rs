//! What a comparison runs: runs and seeds, algorithms, the two equal-budget experiments,
//! the equal-precision bands and the BAS sweeps. Every option is checked before any run.

use crate::solve::Algorithm;
use crate::validation::{Count, Documented, Problems, Range, ValidationError};
use serde::{Deserialize, Serialize};

/// Most runs per row.
const RUNS: Count = Count::new(1, 100);
/// Most bands, sweeps, or values per sweep.
const MAX_LIST: usize = 10;
/// Range of an equal-evaluation budget per sample.
const EVALUATIONS_PER_SAMPLE: Count = Count::new(1, 100_000);
/// Range of an equal-time budget per sample (µs).
const MICROSECONDS_PER_SAMPLE: Range = Range::positive(1e6);
/// Range of an equal-precision band (m).
const BAND: Range = Range::positive(1.0);

/// What to run. Over HTTP this is the body of `POST /v1/comparisons` next to the plan
/// request; absent fields take the defaults below.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct CompareOptions {
    /// Runs per algorithm and setting.
    pub runs: u32,
    /// Seeds are `first_seed .. first_seed + runs`.
    pub first_seed: u64,
    /// Algorithms (at least one, each once).
    pub algorithms: Vec<Algorithm>,
    /// Equal-evaluation budget per sample (Table 1); `null` skips it.
    pub evaluations_per_sample: Option<u64>,
    /// Equal-time budget per sample, µs (Table 1); `null` skips it.
    pub microseconds_per_sample: Option<f64>,
    /// Error bands of the equal-precision experiment (Table 2), m; empty skips it.
    pub bands: Vec<f64>,
    /// BAS parameter sweeps (Figs. 4–6); empty skips them.
    pub sweeps: Vec<Sweep>,
}

/// One BAS parameter swept over values.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub struct Sweep {
    /// Which parameter.
    pub parameter: SweepParameter,
    /// Values (at most 10), each validated as the solver parameter would be.
    pub values: Vec<f64>,
}

/// The BAS parameters a sweep may vary (the paper's Figs. 4–6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "server", derive(utoipa::ToSchema))]
pub enum SweepParameter {
    /// Explorations n per round (Fig. 4).
    Explorations,
    /// Antenna factor c1 (Fig. 5).
    C1,
    /// Step factor c2 (Fig. 6).
    C2,
}

impl SweepParameter {
    /// The parameter's name.
    pub fn name(self) -> &'static str {
        crate::names::variant_name(&self)
    }
}

impl Default for CompareOptions {
    fn default() -> Self {
        let sweep = |parameter, v: [f64; 3]| Sweep {
            parameter,
            values: v.to_vec(),
        };
        Self {
            runs: 25,
            first_seed: 1,
            algorithms: Algorithm::ALL.to_vec(),
            evaluations_per_sample: Some(500),
            microseconds_per_sample: Some(50.0),
            bands: vec![1e-3],
            sweeps: vec![
                sweep(SweepParameter::Explorations, [1.0, 5.0, 50.0]),
                sweep(SweepParameter::C1, [0.5, 5.0, 25.0]),
                sweep(SweepParameter::C2, [0.5, 5.0, 25.0]),
            ],
        }
    }
}

impl CompareOptions {
    /// Checks the options' own bounds (pointers relative to the options). Sweep values
    /// are checked as BAS parameters when the runs are set up, before any of them runs.
    pub fn validate(&self) -> Result<(), ValidationError> {
        let mut p = Problems::default();
        p.count("/runs", u64::from(self.runs), RUNS);
        if self.first_seed.checked_add(u64::from(self.runs)).is_none() {
            p.push("/first_seed", "first_seed + runs must fit in 64 bits");
        }
        if self.algorithms.is_empty() {
            p.push(
                "/algorithms",
                format!("must name at least one algorithm ({})", Algorithm::known()),
            );
        }
        for (i, a) in self.algorithms.iter().enumerate() {
            if self.algorithms[..i].contains(a) {
                p.push(format!("/algorithms/{i}"), format!("'{a}' is listed twice"));
            }
        }
        if let Some(n) = self.evaluations_per_sample {
            p.count("/evaluations_per_sample", n, EVALUATIONS_PER_SAMPLE);
        }
        if let Some(us) = self.microseconds_per_sample {
            p.within("/microseconds_per_sample", us, MICROSECONDS_PER_SAMPLE);
        }
        if self.bands.len() > MAX_LIST {
            p.push("/bands", format!("at most {MAX_LIST} bands"));
        }
        for (i, &b) in self.bands.iter().enumerate() {
            p.within(&format!("/bands/{i}"), b, BAND);
        }
        if self.sweeps.len() > MAX_LIST {
            p.push("/sweeps", format!("at most {MAX_LIST} sweeps"));
        }
        for (i, sw) in self.sweeps.iter().enumerate() {
            if sw.parameter == SweepParameter::Explorations {
                for (j, v) in sw.values.iter().enumerate() {
                    if v.fract() != 0.0 || !v.is_finite() {
                        p.push(
                            format!("/sweeps/{i}/values/{j}"),
                            format!("explorations must be a whole number (got {v})"),
                        );
                    }
                }
            }
            if sw.values.is_empty() || sw.values.len() > MAX_LIST {
                p.push(
                    format!("/sweeps/{i}/values"),
                    format!("must hold 1 to {MAX_LIST} values (got {})", sw.values.len()),
                );
            }
        }
        p.finish()
    }

    /// The seeds of every row.
    pub fn seeds(&self) -> Vec<u64> {
        (0..u64::from(self.runs))
            .map(|i| self.first_seed + i)
            .collect()
    }
}

/// The documented bounds of [`CompareOptions`], for the OpenAPI document.
pub fn documented_bounds() -> [Documented; 4] {
    [
        Documented::count("CompareOptions", "runs", RUNS),
        Documented::count(
            "CompareOptions",
            "evaluations_per_sample",
            EVALUATIONS_PER_SAMPLE,
        ),
        Documented::number(
            "CompareOptions",
            "microseconds_per_sample",
            MICROSECONDS_PER_SAMPLE,
        ),
        Documented::number("CompareOptions", "bands[]", BAND),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bad_option_is_named_at_once() {
        let options = CompareOptions {
            runs: 0,
            algorithms: vec![Algorithm::Bas, Algorithm::Bas],
            evaluations_per_sample: Some(0),
            bands: vec![2.0],
            sweeps: vec![Sweep {
                parameter: SweepParameter::Explorations,
                values: vec![1.5],
            }],
            ..CompareOptions::default()
        };
        let e = options.validate().expect_err("invalid");
        let pointers: Vec<&str> = e.errors.iter().map(|e| e.pointer.as_str()).collect();
        assert_eq!(
            pointers,
            [
                "/runs",
                "/algorithms/1",
                "/evaluations_per_sample",
                "/bands/0",
                "/sweeps/0/values/0"
            ]
        );
        let none = CompareOptions {
            algorithms: vec![],
            ..CompareOptions::default()
        };
        assert_eq!(
            none.validate().expect_err("empty").errors[0].pointer,
            "/algorithms"
        );
        assert!(CompareOptions::default().validate().is_ok());
    }
}
