//! One description of every input key: the JSON Schema, the templates and the
//! parameter reference all come from the declarations beside the keys, and they agree
//! with the program on every shipped file and on the bad-scenario corpus.

use std::path::{Path, PathBuf};

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use trackdyn::scenario::study::StudySpec;
use trackdyn::scenario::{self, embedded, foundation3d, schema, Scenario};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn regenerate_hint(what: &str, cmd: &str) -> String {
    format!("{what} is generated from the declarations: run `{cmd}` and commit the result")
}

/// TOML text as the JSON an editor's schema checker sees.
fn as_json(text: &str) -> Value {
    let t: toml::Table = text.parse().expect("TOML");
    serde_json::to_value(t).expect("JSON")
}

fn validator(schema: &Value) -> jsonschema::Validator {
    jsonschema::validator_for(schema).expect("the schema compiles")
}

/// A JSON pointer (`/track/mat/zones/1/start_m`) as a dotted key (`track.mat.zones[1].start_m`).
fn dotted(pointer: &str) -> String {
    let mut s = String::new();
    for seg in pointer.split('/').skip(1) {
        if seg.parse::<usize>().is_ok() {
            s += &format!("[{seg}]");
        } else {
            if !s.is_empty() {
                s.push('.');
            }
            s += seg;
        }
    }
    s
}

/// The dotted keys at which `instance` fails `schema`.
fn failures(v: &jsonschema::Validator, instance: &Value) -> Vec<String> {
    v.iter_errors(instance)
        .map(|e| dotted(e.instance_path().as_str()))
        .collect()
}

#[test]
fn the_templates_are_generated_from_the_declarations() {
    let text = std::fs::read_to_string(root().join("scenarios/paper-case3.toml")).unwrap();
    assert!(
        text == Scenario::template(),
        "{}",
        regenerate_hint(
            "scenarios/paper-case3.toml",
            "trackdyn schema scenario --format template --out scenarios/paper-case3.toml --force"
        )
    );
    let text = std::fs::read_to_string(root().join("scenarios/foundation/tunnel-3d.toml")).unwrap();
    assert!(
        text == foundation3d::template(),
        "{}",
        regenerate_hint(
            "scenarios/foundation/tunnel-3d.toml",
            "trackdyn schema foundation --format template --out scenarios/foundation/tunnel-3d.toml --force"
        )
    );
    let ground_text =
        std::fs::read_to_string(root().join("scenarios/ground/paper-tunnel.toml")).unwrap();
    assert!(
        ground_text == trackdyn::scenario::ground::template(),
        "{}",
        regenerate_hint(
            "scenarios/ground/paper-tunnel.toml",
            "trackdyn schema ground --format template --out scenarios/ground/paper-tunnel.toml --force"
        )
    );
    // And each reads back as the defaults it documents.
    assert_eq!(
        foundation3d::parse(&text, "t", &[]).unwrap(),
        Default::default()
    );
}

/// The part of docs/parameters.md between `<!-- BEGIN name -->` and `<!-- END name -->`.
fn generated_block(doc: &str, name: &str) -> String {
    let begin = format!("<!-- BEGIN {name} -->\n");
    let end = format!("<!-- END {name} -->");
    let a = doc.find(&begin).unwrap_or_else(|| panic!("no {begin:?}")) + begin.len();
    let b = doc[a..].find(&end).unwrap_or_else(|| panic!("no {end:?}")) + a;
    doc[a..b].to_string()
}

#[test]
fn the_parameter_reference_is_generated_from_the_declarations() {
    let doc = std::fs::read_to_string(root().join("docs/parameters.md")).unwrap();
    assert!(
        generated_block(&doc, "trackdyn schema scenario --format markdown")
            == schema::reference_table(Scenario::schema(), &Scenario::default()),
        "{}",
        regenerate_hint(
            "docs/parameters.md's scenario table",
            "trackdyn schema scenario --format markdown"
        )
    );
    assert!(
        generated_block(&doc, "trackdyn schema foundation --format markdown")
            == schema::reference_table(
                foundation3d::schema(),
                &foundation3d::Foundation3dFile::default()
            ),
        "{}",
        regenerate_hint(
            "docs/parameters.md's 3D model table",
            "trackdyn schema foundation --format markdown"
        )
    );
}

/// Every key of the scenario's schema, in every kind of a tagged table, is a row of the
/// reference and (where the default has it, or it has an example) a line of the
/// template; so a key declared with a range is documented in both and checked.
#[test]
fn every_declared_key_is_in_the_template_and_the_reference() {
    let rows = schema::key_rows(Scenario::schema(), &Scenario::default());
    let template = Scenario::template();
    let sc = Scenario::default();
    let defaults = toml::Table::try_from(&sc).unwrap();
    for r in &rows {
        assert!(!r.description.is_empty(), "{} has no description", r.key);
        // The keys of the default's own tables are written out (or commented) in it.
        let name = r.key.split(' ').next().unwrap().rsplit('.').next().unwrap();
        let in_default_kind = !r.key.contains("(kind") || r.key.contains("\"random\"");
        if r.key.starts_with("defects[]") {
            // Commented examples: every key that has a default or an example.
            let kind = r.key.split('"').nth(1).unwrap();
            let block = &template[template.find(&format!("# kind = \"{kind}\"")).unwrap()..];
            let block = &block[..block.find("#\n").unwrap_or(block.len())];
            if r.default != "omitted" || name == "spacing_m" {
                // (a flat's depth_mm, omitted for a sharp flat, has no example)
                assert!(
                    block.contains(&format!("# {name} = ")),
                    "{} is not in the template",
                    r.key
                );
            }
        } else if in_default_kind && !r.key.contains("[]") {
            let top = r.key.split('.').next().unwrap();
            if defaults.contains_key(top) {
                let full = r.key.split(' ').next().unwrap();
                assert!(
                    template.contains(&format!("\n{name} = "))
                        || template.contains(&format!("\n# {name} = "))
                        || template.contains(&format!("\n[[{full}]]\n")),
                    "{} is not in the template",
                    r.key
                );
            }
        }
    }
    assert!(rows.len() > 80, "only {} keys", rows.len());
    for key in [
        "vehicle.car_body_mass_kg",
        "track.mat.zones[].stiffness_n_per_mm3",
        "irregularity.spectra[].a (kind = \"sato\")",
        "irregularity.amplitude_mm (kind = \"harmonic\")",
        "defects[].dip_angle_mrad (kind = \"joint\")",
        "contact.patch_length_mm",
    ] {
        assert!(rows.iter().any(|r| r.key == key), "no row for {key}");
    }
}

/// The template's commented examples of `[[defects]]`, one of each kind, make a
/// valid scenario once uncommented: they show keys that work together.
#[test]
fn the_templates_examples_are_valid() {
    let t = Scenario::template();
    let i = t.find("# Discrete defects").expect("the defects' examples");
    let mut text = t[..i].to_string();
    for line in t[i..].lines() {
        let Some(l) = line.strip_prefix("# ") else {
            continue;
        };
        let is_key = l
            .split_once(" = ")
            .is_some_and(|(k, _)| k.chars().all(|c| c.is_ascii_lowercase() || c == '_'));
        if l.starts_with("[[") || is_key {
            text += l.split(" #").next().unwrap().trim_end();
            text.push('\n');
        }
    }
    let sc = scenario::parse(&text, "examples", &[]).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(sc.defects.len(), 3);
    let errors: Vec<_> = scenario::validate(&sc)
        .into_iter()
        .filter(|f| f.severity == scenario::Severity::Error)
        .collect();
    assert!(errors.is_empty(), "{errors:?}");
}

/// A section declared as the scenario's are: a range beside its key is all it takes for
/// the key to be checked, described in the template, in the schema and in the reference.
#[test]
fn a_key_with_a_range_is_checked_documented_and_in_the_schema() {
    /// A test section.
    #[derive(Serialize, Deserialize, JsonSchema)]
    #[serde(deny_unknown_fields, default)]
    struct Section {
        /// How long the thing is (a source).
        #[schemars(transform = schema::positive)]
        thing_length_m: f64,
        /// How many there are.
        #[schemars(range(min = 1, max = 16))]
        count: usize,
    }
    impl Default for Section {
        fn default() -> Self {
            Section {
                thing_length_m: 2.5,
                count: 3,
            }
        }
    }
    /// A test file.
    #[derive(Serialize, Deserialize, JsonSchema, Default)]
    #[serde(deny_unknown_fields, default)]
    struct File {
        section: Section,
    }
    let s = schema::build::<File>("test");
    let bad = File {
        section: Section {
            thing_length_m: 0.0,
            count: 17,
        },
    };
    let found: Vec<String> = schema::check_ranges(&s, &bad)
        .iter()
        .map(|f| f.to_string())
        .collect();
    assert_eq!(
        found,
        [
            "error: section.thing_length_m = 0: must be > 0",
            "error: section.count = 17: must be 1 to 16"
        ]
    );
    assert!(schema::check_ranges(&s, &File::default()).is_empty());
    let t = schema::template(&s, &File::default(), "Test.");
    assert!(
        t.contains("# How long the thing is (a source). [m; > 0]\nthing_length_m = 2.5\n"),
        "{t}"
    );
    assert!(
        t.contains("# How many there are. [1 to 16]\ncount = 3\n"),
        "{t}"
    );
    let p = &s["$defs"]["Section"]["properties"]["thing_length_m"];
    assert_eq!(p["exclusiveMinimum"], 0);
    assert_eq!(p["x-unit"], "m");
    assert_eq!(p["default"], 2.5);
    let table = schema::reference_table(&s, &File::default());
    assert!(
        table.contains(
            "| `section.thing_length_m` | 2.5 | m | > 0 | How long the thing is (a source). |"
        ),
        "{table}"
    );
}

fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            toml_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}

/// Every embedded scenario and every file under scenarios/ and studies/ validates
/// against the schema of its kind, as an editor checks it.
#[test]
fn every_shipped_file_validates_against_its_schema() {
    let scen = validator(Scenario::schema());
    let study = validator(StudySpec::schema());
    let found = validator(foundation3d::schema());
    let ground = validator(trackdyn::scenario::ground::schema());
    let fit = validator(trackdyn::fit::FitSpec::schema());
    let design = validator(trackdyn::fit::DesignSpec::schema());
    for (name, text) in embedded::ALL {
        let f = failures(&scen, &as_json(text));
        assert!(f.is_empty(), "{name}: {f:?}");
    }
    let mut files = Vec::new();
    toml_files(&root().join("scenarios"), &mut files);
    toml_files(&root().join("studies"), &mut files);
    toml_files(&root().join("fits"), &mut files);
    toml_files(&root().join("designs"), &mut files);
    assert!(files.len() >= 19, "{files:?}");
    for p in &files {
        let text = std::fs::read_to_string(p).unwrap();
        let v = if p.starts_with(root().join("studies")) {
            &study
        } else if p.starts_with(root().join("fits")) {
            &fit
        } else if p.starts_with(root().join("designs")) {
            &design
        } else if p.starts_with(root().join("scenarios/foundation")) {
            &found
        } else if p.starts_with(root().join("scenarios/ground")) {
            &ground
        } else {
            &scen
        };
        let f = failures(v, &as_json(&text));
        assert!(f.is_empty(), "{}: {f:?}", p.display());
    }
}

/// The fit and design templates (`fit --init`, `design --init`) read back as valid
/// files, and validate against their schemas.
#[test]
fn the_fit_and_design_templates_are_valid_files() {
    use trackdyn::fit::{load_design, load_fit, maxima_keys, DesignSpec, FitSpec};
    let dir = std::env::temp_dir().join(format!("trackdyn-templates-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("fit.toml");
    std::fs::write(&f, FitSpec::template()).unwrap();
    let (fit, _, _) = load_fit(&f, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert!(fit.validate(&maxima_keys()).is_empty());
    assert!(failures(
        &validator(FitSpec::schema()),
        &as_json(&FitSpec::template())
    )
    .is_empty());
    let d = dir.join("design.toml");
    std::fs::write(&d, DesignSpec::template()).unwrap();
    let (design, _, _) = load_design(&d, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert!(design.validate(&maxima_keys()).is_empty());
    assert!(failures(
        &validator(DesignSpec::schema()),
        &as_json(&DesignSpec::template())
    )
    .is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The bad-scenario corpus against the schema: where the program rejects a file for a
/// key's type, name or range, the schema rejects it at that key (or at the table that
/// holds it, for a tagged table); the rules between keys are the program's alone.
#[test]
fn the_schema_fails_bad_scenarios_where_the_program_does() {
    let v = validator(Scenario::schema());
    let dir = root().join("tests/bad_scenarios");
    let mut checked = 0;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "toml") && !p.with_extension("args").exists()
        })
        .collect();
    files.sort();
    for p in &files {
        let text = std::fs::read_to_string(p).unwrap();
        let Ok(t) = text.parse::<toml::Table>() else {
            continue; // a TOML syntax error: no document to check
        };
        let Ok(json) = serde_json::to_value(&t) else {
            continue; // nan or inf: JSON has no such number
        };
        let program: Vec<String> = match scenario::parse(&text, "x", &[]) {
            Err(scenario::ScenarioError::Input(d)) => {
                d.iter().filter_map(|d| d.key.clone()).collect()
            }
            Err(_) => continue,
            Ok(sc) => sc.check_ranges().into_iter().map(|f| f.key).collect(),
        };
        if program.is_empty() {
            continue; // a rule between keys, or a file it names
        }
        let schema = failures(&v, &json);
        let name = p.file_name().unwrap().to_string_lossy();
        assert!(
            program
                .iter()
                .any(|k| schema.iter().any(|s| k.starts_with(s.as_str()))),
            "{name}: the program names {program:?}, the schema {schema:?}"
        );
        checked += 1;
    }
    assert!(
        checked >= 25,
        "only {checked} bad scenarios checked against the schema"
    );
}

#[test]
fn units_are_read_from_key_names() {
    for (k, u) in [
        ("speed_km_h", Some("km/h")),
        ("stiffness_n_per_mm3", Some("N/mm^3")),
        ("damping_n_s_per_m3", Some("N s/m^3")),
        ("car_body_pitch_inertia_kg_m2", Some("kg m^2")),
        ("density_kg_m3", Some("kg/m^3")),
        ("area_m2", Some("m^2")),
        ("time_step_s", Some("s")),
        ("length_m", Some("m")),
        ("constant_m_per_n2_3", Some("m/N^(2/3)")),
        ("seed", None),
        ("vehicles", None),
    ] {
        assert_eq!(schema::unit_of(k), u, "{k}");
    }
}
