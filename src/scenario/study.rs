//! The study file (TOML): a list of cases, the reference case and the design rule; its
//! schema and its checks. `study::load` reads it with located diagnostics.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::validate::{Finding, V};

/// The paper's study, shipped in the binary.
pub const PAPER: &str = include_str!("../../studies/paper.toml");

/// A trackdyn study (`trackdyn study`): cases run side by side, compared in Table 5 and
/// by their insertion loss against a reference case, with the paper's design rule.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// The study's name (its output directory's default).
    pub name: String,
    /// One line on what the study is.
    #[serde(default)]
    pub description: String,
    /// The case the vibration-suppression effect is measured against (one of `cases`).
    pub reference: String,
    /// Seeds per random case unless `--seeds` is given.
    #[serde(default = "one")]
    #[schemars(range(min = 1))]
    pub seeds: usize,
    /// The softest mat that keeps the rail within a limit, interpolated between uniform
    /// cases (the paper's conclusion 3).
    #[serde(default)]
    pub design_rule: Option<DesignRuleSpec>,
    /// The cases, each a scenario with overrides.
    #[schemars(length(min = 1), extend("x-why" = "a study runs cases"))]
    pub cases: Vec<CaseSpec>,
}

fn one() -> usize {
    1
}

/// One case of a study.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    /// The case's name, unique in the study, without path separators.
    pub name: String,
    /// An embedded scenario name or a file path (relative to the study file).
    pub scenario: String,
    /// Overrides, as for `trackdyn run --set`.
    #[serde(default)]
    pub set: Vec<String>,
}

/// The design rule: the mat stiffness at which the rail displacement meets a limit.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignRuleSpec {
    /// The limit of the rail displacement (2 mm: the code limit the paper cites).
    #[serde(default = "two")]
    #[schemars(transform = crate::scenario::schema::positive)]
    pub rail_displacement_limit_mm: f64,
    /// Uniform-mat cases to interpolate between (each must have a single mat stiffness).
    pub cases: Vec<String>,
}

fn two() -> f64 {
    2.0
}

impl StudySpec {
    /// The study file's JSON Schema (`trackdyn schema study`).
    pub fn schema() -> &'static serde_json::Value {
        static S: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
        crate::scenario::schema::once::<StudySpec>(&S, "https://trackdyn.dev/schema/study.json")
    }

    /// Every problem the file has by itself: each key's own range, as declared beside
    /// it, then the rules between keys.
    pub fn validate(&self) -> Vec<Finding> {
        let mut v = V {
            out: crate::scenario::schema::check_ranges(Self::schema(), self),
        };
        check_case_names(&self.cases, &mut v);
        if !self.cases.iter().any(|c| c.name == self.reference) {
            v.err(
                "reference",
                format!("{:?}", self.reference),
                "must name one of the cases",
            );
        }
        if let Some(d) = &self.design_rule {
            if d.cases.len() < 2 {
                v.err("design_rule.cases", "", "name at least two uniform cases");
            }
            for (i, n) in d.cases.iter().enumerate() {
                if !self.cases.iter().any(|c| &c.name == n) {
                    v.err(
                        &format!("design_rule.cases[{i}]"),
                        format!("{n:?}"),
                        "must name one of the cases",
                    );
                }
            }
        }
        v.out
    }
}

/// The cases' names (of a study, a fit): non-empty, no path separators (each names a
/// directory), unique.
pub(crate) fn check_case_names(cases: &[CaseSpec], v: &mut V) {
    for (i, c) in cases.iter().enumerate() {
        if c.name.is_empty() || c.name.contains(['/', '\\']) || c.name.starts_with('.') {
            v.err(
                &format!("cases[{i}].name"),
                format!("{:?}", c.name),
                "must be a non-empty name without path separators",
            );
        }
        if cases[..i].iter().any(|d| d.name == c.name) {
            v.err(
                &format!("cases[{i}].name"),
                format!("{:?}", c.name),
                "names must be unique",
            );
        }
    }
}
