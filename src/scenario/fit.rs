//! The fit file and the design file (TOML), their schemas, defaults and checks
//! (`fit::load_fit` and `fit::load_design` read them with located diagnostics).
//!
//! A fit names cases (scenarios with overrides, as a study does), the parameters (dotted
//! scenario keys with bounds, a scale and a start), the targets (maxima of summary.json
//! and measured one-third-octave band levels) and the optimiser. A design names one
//! scenario, one key with its bounds and the limit a statistic of one maximum must meet.
//! What can be checked without running is checked here and in `check`: the keys'
//! ranges, the names, the bounds and starts, that every parameter key is a real-valued
//! key of every case it applies to, every target's key and case.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::study::{check_case_names, CaseSpec};
use super::validate::{Finding, V};

/// How a parameter is searched: on its value or on its logarithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Scale {
    /// The search moves the value itself (a quantity known to an absolute precision).
    Linear,
    /// The search moves ln(value) (a positive quantity known to a factor: stiffness,
    /// damping, a roughness level); its standard error is then relative.
    Log,
}

/// The derivative-free optimiser.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Nelder and Mead's simplex (argmin's NelderMead), on the parameters mapped to the
    /// unit cube of their bounds; a point outside is evaluated at the nearest bound and
    /// penalised by its distance.
    NelderMead,
}

/// A model-updating run (`trackdyn fit`): the cases are run at every trial set of
/// parameter values over the same seeds; the optimum minimises the sum of the squared,
/// uncertainty-weighted log-ratios of model to measurement (dB differences for levels).
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FitSpec {
    /// The fit's name.
    pub name: String,
    /// One line on what is fitted to what.
    #[serde(default)]
    pub description: String,
    /// Irregularity seeds per random case: the scenario's seed and the next ones, the
    /// same in every evaluation (common random numbers), so that the objective is a
    /// smooth function of the parameters.
    #[serde(default = "three")]
    #[schemars(range(min = 1, max = 1000))]
    pub seeds: usize,
    /// The cases, fitted together, each a scenario with overrides (as in a study).
    #[schemars(length(min = 1), extend("x-why" = "a fit runs cases"))]
    pub cases: Vec<CaseSpec>,
    /// The parameters: dotted scenario keys (`irregularity.spectra[1].a`).
    #[schemars(length(min = 1), extend("x-why" = "a fit varies parameters"))]
    pub parameters: Vec<ParameterSpec>,
    /// Targets on the maxima of summary.json.
    #[serde(default)]
    pub targets: Vec<TargetSpec>,
    /// Targets on measured one-third-octave band levels at an observation point.
    #[serde(default)]
    pub band_targets: Vec<BandTargetSpec>,
    /// The search.
    #[serde(default)]
    pub optimiser: OptimiserSpec,
}

fn three() -> usize {
    3
}

/// One fitted parameter.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Its name in the reports (default: the key).
    #[serde(default)]
    pub name: String,
    /// The dotted scenario key it sets, e.g. `track.mat.damping_n_s_per_m3` or
    /// `irregularity.spectra[1].a`; a real-valued key of every case it applies to.
    pub key: String,
    /// The lower bound, in the key's unit.
    pub min: f64,
    /// The upper bound, in the key's unit.
    pub max: f64,
    /// Where the search starts, within the bounds.
    pub start: f64,
    /// linear, or log (bounds then positive).
    #[serde(default = "linear")]
    pub scale: Scale,
    /// The cases it applies to (default: all, one value shared by them). A value per
    /// case is a parameter per case: the same key, each naming its case.
    #[serde(default)]
    pub cases: Vec<String>,
}

fn linear() -> Scale {
    Scale::Linear
}

/// A target on one maximum of one case, compared on the mean over the seeds.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// The case (one of `cases`).
    pub case: String,
    /// A key of summary.json's `maxima`, e.g. `rail_displacement_mm`.
    pub key: String,
    /// The measured (or published) value, in the key's unit.
    pub measured: f64,
    /// Its uncertainty as a standard deviation of ln(value) (0.1: about 10 %); for every
    /// key but a level in dB.
    #[serde(default)]
    #[schemars(transform = crate::scenario::schema::positive)]
    pub relative_uncertainty: Option<f64>,
    /// Its uncertainty in dB, for a level (a key ending in `_db`).
    #[serde(default)]
    #[schemars(transform = crate::scenario::schema::positive)]
    pub uncertainty_db: Option<f64>,
    /// Where the value comes from (shown in the reports).
    #[serde(default)]
    pub source: String,
}

/// Which beam's levels a band target is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Beam {
    Rail,
    Slab,
    Tunnel,
}

impl Beam {
    pub fn name(self) -> &'static str {
        match self {
            Beam::Rail => "rail",
            Beam::Slab => "slab",
            Beam::Tunnel => "tunnel",
        }
    }
}

/// Measured one-third-octave band levels (RMS, dB re 1e-6 m/s², as spectra.csv) at an
/// observation point of one case, compared band by band on the mean over the seeds.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BandTargetSpec {
    /// The case (one of `cases`; its scenario must make the band assessment).
    pub case: String,
    /// A CSV file (relative to the fit file) with the columns `centre_hz,level_db`: the
    /// nominal band centres and the measured levels.
    pub file: String,
    /// The observation point, m (one of the case's `output.observation_points_m`).
    pub x_m: f64,
    /// rail, slab or tunnel.
    pub beam: Beam,
    /// The uncertainty of every band level, dB.
    #[schemars(transform = crate::scenario::schema::positive)]
    pub uncertainty_db: f64,
}

/// The search and its budget.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OptimiserSpec {
    /// The method.
    #[serde(default = "nelder_mead")]
    pub method: Method,
    /// The most evaluations the search makes (one evaluation runs every case and seed).
    #[serde(default = "sixty")]
    #[schemars(range(min = 1, max = 100000))]
    pub max_evaluations: usize,
    /// The search stops when the standard deviation of the objective over the simplex
    /// falls below this.
    #[serde(default = "objective_tolerance")]
    #[schemars(transform = crate::scenario::schema::positive)]
    pub objective_tolerance: f64,
    /// The time step of the search, s (default: each case's own). A coarser step is
    /// cheaper; the optimum is then evaluated again at each case's own step and both are
    /// reported.
    #[serde(default)]
    #[schemars(transform = crate::scenario::schema::positive)]
    pub time_step_s: Option<f64>,
    /// The Jacobian's finite-difference step, as a fraction of each parameter's range in
    /// its scale (central differences, one-sided at a bound).
    #[serde(default = "jacobian_step")]
    #[schemars(range(min = 1e-6, max = 0.25))]
    pub jacobian_step: f64,
}

fn nelder_mead() -> Method {
    Method::NelderMead
}
fn sixty() -> usize {
    60
}
fn objective_tolerance() -> f64 {
    1e-3
}
fn jacobian_step() -> f64 {
    0.02
}

impl Default for OptimiserSpec {
    fn default() -> Self {
        OptimiserSpec {
            method: Method::NelderMead,
            max_evaluations: sixty(),
            objective_tolerance: objective_tolerance(),
            time_step_s: None,
            jacobian_step: jacobian_step(),
        }
    }
}

/// The statistic over the seeds that a design limit is put on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Statistic {
    /// The mean over the seeds.
    Mean,
    /// The largest over the seeds.
    Max,
    /// The mean plus `k` sample standard deviations.
    MeanPlusKSd,
}

/// Which side of the limit is acceptable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum LimitKind {
    /// The statistic must not exceed the limit (a displacement, a force).
    AtMost,
    /// The statistic must reach at least the limit (an insertion loss).
    AtLeast,
}

/// A design question (`trackdyn design`): the value of one key at which a statistic over
/// seeds of one maximum meets a limit, found by bracketing and Brent's method on the
/// same seeds at every value.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// The design's name.
    pub name: String,
    /// One line on the question.
    #[serde(default)]
    pub description: String,
    /// An embedded scenario name or a file path (relative to the design file).
    pub scenario: String,
    /// Overrides, as for `trackdyn run --set`.
    #[serde(default)]
    pub set: Vec<String>,
    /// Irregularity seeds (the scenario's seed and the next ones) for a random case.
    #[serde(default = "three")]
    #[schemars(range(min = 1, max = 1000))]
    pub seeds: usize,
    /// The dotted scenario key designed, e.g. `track.mat.zones[0].stiffness_n_per_mm3`
    /// (a zoned case names the zone).
    pub key: String,
    /// Its lower bound.
    pub min: f64,
    /// Its upper bound.
    pub max: f64,
    /// linear, or log (bounds then positive).
    #[serde(default = "log")]
    pub scale: Scale,
    /// The maximum of summary.json the limit is on.
    #[serde(default = "rail_displacement")]
    pub quantity: String,
    /// mean, max, or mean-plus-k-sd over the seeds.
    #[serde(default = "mean")]
    pub statistic: Statistic,
    /// k of mean-plus-k-sd.
    #[serde(default = "one_f")]
    #[schemars(range(min = 0))]
    pub k: f64,
    /// The limit, in the quantity's unit (2 mm: the rail displacement limit the paper
    /// cites for 300 km/h).
    pub limit: f64,
    /// at-most: the statistic must not exceed the limit; at-least: it must reach it.
    #[serde(default = "at_most")]
    pub limit_kind: LimitKind,
    /// The width of the final bracket in the key's scale: relative for log (0.01: 1 %),
    /// in the key's unit for linear.
    #[serde(default = "tolerance")]
    #[schemars(transform = crate::scenario::schema::positive)]
    pub tolerance: f64,
    /// The most evaluations (one evaluation runs every seed).
    #[serde(default = "thirty")]
    #[schemars(range(min = 2, max = 10000))]
    pub max_evaluations: usize,
    /// The time step, s (default: the scenario's own).
    #[serde(default)]
    #[schemars(transform = crate::scenario::schema::positive)]
    pub time_step_s: Option<f64>,
}

fn log() -> Scale {
    Scale::Log
}
fn rail_displacement() -> String {
    "rail_displacement_mm".into()
}
fn mean() -> Statistic {
    Statistic::Mean
}
fn one_f() -> f64 {
    1.0
}
fn at_most() -> LimitKind {
    LimitKind::AtMost
}
fn tolerance() -> f64 {
    0.01
}
fn thirty() -> usize {
    30
}

/// Whether a maximum is a level in dB (compared by difference, not by ratio).
pub fn is_level(key: &str) -> bool {
    key.ends_with("_db")
}

fn schema_of<T: JsonSchema>(
    cell: &'static std::sync::OnceLock<serde_json::Value>,
    id: &str,
) -> &'static serde_json::Value {
    crate::scenario::schema::once::<T>(cell, id)
}

impl FitSpec {
    /// The fit file's JSON Schema (`trackdyn schema fit`).
    pub fn schema() -> &'static serde_json::Value {
        static S: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
        schema_of::<FitSpec>(&S, "https://trackdyn.dev/schema/fit.json")
    }

    /// The default fit file, every key described (`trackdyn fit --init`).
    pub fn template() -> String {
        crate::scenario::schema::template(
            Self::schema(),
            &FitSpec::example(),
            "trackdyn fit file: the paper's unknown Sato level and mat damping fitted to the \
             published Table 5 of cases 3 and 7 and to the three site measurements of section 4 \
             (a shorter form of fits/paper-unknowns.toml). Generated from the declarations of \
             src/scenario/fit.rs (`trackdyn fit --init`); docs/fit.md explains every key.",
        )
    }

    /// An example fit: two parameters, two cases, a few targets.
    pub fn example() -> FitSpec {
        let case = |n: &str, s: &str| CaseSpec {
            name: n.into(),
            scenario: s.into(),
            set: Vec::new(),
        };
        let target = |c: &str, k: &str, m: f64| TargetSpec {
            case: c.into(),
            key: k.into(),
            measured: m,
            relative_uncertainty: Some(0.2),
            uncertainty_db: None,
            source: "paper Table 5".into(),
        };
        FitSpec {
            name: "paper-unknowns".into(),
            description: "Sato level and mat damping against Table 5 of cases 3 and 7".into(),
            seeds: 3,
            cases: vec![case("case3", "paper-case3"), case("case7", "paper-case7")],
            parameters: vec![
                ParameterSpec {
                    name: "sato_a".into(),
                    key: "irregularity.spectra[1].a".into(),
                    min: 4.15e-8,
                    max: 1.2e-6,
                    start: 3.15e-7,
                    scale: Scale::Log,
                    cases: Vec::new(),
                },
                ParameterSpec {
                    name: "mat_damping".into(),
                    key: "track.mat.damping_n_s_per_m3".into(),
                    min: 5e3,
                    max: 2e5,
                    start: 3.5e4,
                    scale: Scale::Log,
                    cases: Vec::new(),
                },
            ],
            targets: vec![
                target("case3", "rail_acceleration_m_s2", 1356.18),
                target("case7", "rail_acceleration_m_s2", 1354.55),
                target("case3", "slab_acceleration_m_s2", 113.49),
                TargetSpec {
                    case: "case3".into(),
                    key: "tunnel_vibration_level_db".into(),
                    measured: 113.56,
                    relative_uncertainty: None,
                    uncertainty_db: Some(3.0),
                    source: "paper Table 5".into(),
                },
            ],
            band_targets: Vec::new(),
            optimiser: OptimiserSpec {
                time_step_s: Some(2e-5),
                ..OptimiserSpec::default()
            },
        }
    }

    /// The names of the parameters (the key when no name is given).
    pub fn parameter_names(&self) -> Vec<String> {
        self.parameters
            .iter()
            .map(|p| {
                if p.name.is_empty() {
                    p.key.clone()
                } else {
                    p.name.clone()
                }
            })
            .collect()
    }

    /// Every problem the file has by itself (without reading its scenarios); `maxima`
    /// are the keys a target may name (summary.json's maxima).
    pub fn validate(&self, maxima: &[String]) -> Vec<Finding> {
        let mut v = V {
            out: crate::scenario::schema::check_ranges(Self::schema(), self),
        };
        check_case_names(&self.cases, &mut v);
        let names = self.parameter_names();
        for (i, p) in self.parameters.iter().enumerate() {
            check_bounds(
                &format!("parameters[{i}]"),
                p.min,
                p.max,
                Some(p.start),
                p.scale,
                &mut v,
            );
            for (j, c) in p.cases.iter().enumerate() {
                if !self.cases.iter().any(|x| &x.name == c) {
                    v.err(
                        &format!("parameters[{i}].cases[{j}]"),
                        format!("{c:?}"),
                        format!("must name one of the cases ({})", case_list(&self.cases)),
                    );
                }
            }
            if names[..i].contains(&names[i]) {
                v.err(
                    &format!("parameters[{i}].name"),
                    format!("{:?}", names[i]),
                    "names must be unique (give each parameter of the same key its own `name`)",
                );
            }
        }
        if self.targets.is_empty() && self.band_targets.is_empty() {
            v.err(
                "targets",
                "",
                "the fit has no targets; give at least one `[[targets]]` or `[[band_targets]]`",
            );
        }
        for (i, t) in self.targets.iter().enumerate() {
            if !self.cases.iter().any(|x| x.name == t.case) {
                v.err(
                    &format!("targets[{i}].case"),
                    format!("{:?}", t.case),
                    format!("must name one of the cases ({})", case_list(&self.cases)),
                );
            }
            if !maxima.contains(&t.key) {
                let hint = crate::scenario::diagnostic::nearest(
                    &t.key,
                    &maxima.iter().map(|s| s.as_str()).collect::<Vec<_>>(),
                )
                .map(|n| format!("; did you mean `{n}`?"))
                .unwrap_or_default();
                v.err(
                    &format!("targets[{i}].key"),
                    format!("{:?}", t.key),
                    format!(
                        "not a maximum of summary.json (allowed: {}){hint}",
                        maxima.join(", ")
                    ),
                );
                continue;
            }
            if !t.measured.is_finite() || (!is_level(&t.key) && t.measured <= 0.0) {
                v.err(
                    &format!("targets[{i}].measured"),
                    t.measured,
                    if is_level(&t.key) {
                        "must be a finite level in dB"
                    } else {
                        "must be positive (the targets are compared by their log-ratio)"
                    },
                );
            }
            match (is_level(&t.key), t.relative_uncertainty, t.uncertainty_db) {
                (true, _, None) | (true, Some(_), _) => v.err(
                    &format!("targets[{i}]"),
                    "",
                    format!(
                        "{} is a level in dB: give `uncertainty_db` (and no `relative_uncertainty`)",
                        t.key
                    ),
                ),
                (false, None, _) | (false, _, Some(_)) => v.err(
                    &format!("targets[{i}]"),
                    "",
                    format!(
                        "{} is compared by its log-ratio: give `relative_uncertainty` (and no `uncertainty_db`)",
                        t.key
                    ),
                ),
                _ => {}
            }
        }
        for (i, b) in self.band_targets.iter().enumerate() {
            if !self.cases.iter().any(|x| x.name == b.case) {
                v.err(
                    &format!("band_targets[{i}].case"),
                    format!("{:?}", b.case),
                    format!("must name one of the cases ({})", case_list(&self.cases)),
                );
            }
        }
        if let Some(dt) = self.optimiser.time_step_s {
            if !(dt.is_finite() && dt > 0.0) {
                v.err("optimiser.time_step_s", dt, "must be positive");
            }
        }
        v.out
    }
}

impl DesignSpec {
    /// The design file's JSON Schema (`trackdyn schema design`).
    pub fn schema() -> &'static serde_json::Value {
        static S: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
        schema_of::<DesignSpec>(&S, "https://trackdyn.dev/schema/design.json")
    }

    /// The default design file, every key described (`trackdyn design --init`).
    pub fn template() -> String {
        crate::scenario::schema::template(
            Self::schema(),
            &DesignSpec::example(),
            "trackdyn design file: the paper's design rule (conclusion 3), the softest mat of \
             case 3 that keeps the mean rail displacement over three seeds within 2 mm. \
             Generated from the declarations of src/scenario/fit.rs (`trackdyn design --init`); \
             docs/fit.md explains every key.",
        )
    }

    /// The paper's design rule on case 3.
    pub fn example() -> DesignSpec {
        DesignSpec {
            name: "mat-design".into(),
            description: "the softest mat that keeps the rail within 2 mm".into(),
            scenario: "paper-case3".into(),
            set: Vec::new(),
            seeds: 3,
            key: "track.mat.zones[0].stiffness_n_per_mm3".into(),
            min: 0.01,
            max: 4.0,
            scale: Scale::Log,
            quantity: rail_displacement(),
            statistic: Statistic::Mean,
            k: 1.0,
            limit: 2.0,
            limit_kind: LimitKind::AtMost,
            tolerance: tolerance(),
            max_evaluations: thirty(),
            time_step_s: None,
        }
    }

    /// Every problem the file has by itself; `maxima` are the keys `quantity` may name.
    pub fn validate(&self, maxima: &[String]) -> Vec<Finding> {
        let mut v = V {
            out: crate::scenario::schema::check_ranges(Self::schema(), self),
        };
        check_bounds("", self.min, self.max, None, self.scale, &mut v);
        if !maxima.contains(&self.quantity) {
            v.err(
                "quantity",
                format!("{:?}", self.quantity),
                format!(
                    "not a maximum of summary.json (allowed: {})",
                    maxima.join(", ")
                ),
            );
        }
        if !self.limit.is_finite() {
            v.err("limit", self.limit, "must be finite");
        }
        v.out
    }
}

fn case_list(cases: &[CaseSpec]) -> String {
    cases
        .iter()
        .map(|c| c.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The bounds (and start) of a searched key: finite, min < max, start within them,
/// positive on a log scale. `at` prefixes the key names (`parameters[0]`).
fn check_bounds(at: &str, min: f64, max: f64, start: Option<f64>, scale: Scale, v: &mut V) {
    let key = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    let mut values = vec![("min", min), ("max", max)];
    if let Some(s) = start {
        values.push(("start", s));
    }
    for (k, x) in &values {
        if !x.is_finite() {
            v.err(&key(k), x, "must be a finite number");
            return;
        }
        if scale == Scale::Log && *x <= 0.0 {
            v.err(
                &key(k),
                x,
                "must be positive on a log scale (or give scale = \"linear\")",
            );
            return;
        }
    }
    if min >= max {
        v.err(
            &key("min"),
            format!("{min} and {} = {max}", key("max")),
            "the bounds are reversed or equal; min must be below max",
        );
        return;
    }
    if let Some(s) = start {
        if s < min || s > max {
            v.err(
                &key("start"),
                s,
                format!("outside the bounds [{min}, {max}]"),
            );
        }
    }
}
