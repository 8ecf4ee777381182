//! The one description of every input key: the types of the input files, derived with
//! `schemars` from their doc comments (the description, with the value's source), the
//! serde defaults and the range attributes beside each key, become a JSON Schema (draft
//! 2020-12). From it come the range checks of every file (`check_ranges`), the
//! `trackdyn init` templates (`template`), the parameter reference of docs/parameters.md
//! (`reference_table`) and what `trackdyn schema` writes for editors.
//!
//! The unit of a key is in its name (`speed_km_h`, `stiffness_n_per_mm3`); `unit_of`
//! reads it, and the schema carries it as `x-unit`. A range check that needs a reason
//! beside the bound carries it as `x-why`.

use std::sync::OnceLock;

use schemars::{JsonSchema, Schema};
use serde_json::{Map, Value};

use super::validate::{Finding, Severity};

/// A schema built once: `static S: OnceLock<Value>` in the module of the file's type.
pub fn once<T: JsonSchema>(cell: &'static OnceLock<Value>, id: &str) -> &'static Value {
    cell.get_or_init(|| build::<T>(id))
}

/// `exclusiveMinimum: 0` on a key: the value must be > 0.
pub fn positive(s: &mut Schema) {
    s.insert("exclusiveMinimum".into(), 0.into());
}

/// Poisson's ratio of an isotropic solid: -1 < nu < 0.5 (the shear and bulk moduli
/// positive).
pub fn poisson_ratio(s: &mut Schema) {
    s.insert("exclusiveMinimum".into(), (-1).into());
    s.insert("exclusiveMaximum".into(), 0.5.into());
}

/// A one-third-octave table's band: its two keys may be left out (they default to the
/// table's outer band edges, which no constant gives).
pub fn band_from_table(s: &mut Schema) {
    if let Some(Value::Array(req)) = s.get_mut("required") {
        req.retain(|k| k != "min_wavelength_m" && k != "max_wavelength_m");
    }
}

/// The schema of `T` with the unit of every key beside it.
pub fn build<T: JsonSchema>(id: &str) -> Value {
    let generator = schemars::generate::SchemaSettings::draft2020_12().into_generator();
    let mut v = generator.into_root_schema_for::<T>().to_value();
    add_units(&mut v);
    one_line_descriptions(&mut v);
    if let Value::Object(m) = &mut v {
        m.insert("$id".into(), id.into());
    }
    v
}

/// The unit a key's name ends in, as people write it; None for a key without one.
pub fn unit_of(key: &str) -> Option<&'static str> {
    // Longest suffixes first: `_n_s_per_m3` before `_m3`, `_kg_m2` before `_m2`.
    const UNITS: &[(&str, &str)] = &[
        ("_kn_s_per_m", "kN s/m"),
        ("_n_s_per_m3", "N s/m^3"),
        ("_n_s_per_m2", "N s/m^2"),
        ("_n_s_per_m", "N s/m"),
        ("_n_per_mm3", "N/mm^3"),
        ("_kn_per_mm", "kN/mm"),
        ("_m_per_n2_3", "m/N^(2/3)"),
        ("_n_per_m2", "N/m^2"),
        ("_n_per_m", "N/m"),
        ("_kg_m2", "kg m^2"),
        ("_kg_m3", "kg/m^3"),
        ("_rad_m", "rad/m"),
        ("_km_h", "km/h"),
        ("_mrad", "mrad"),
        ("_gpa", "GPa"),
        ("_mpa", "MPa"),
        ("_gib", "GiB"),
        ("_cm2", "cm^2"),
        ("_cm4", "cm^4"),
        ("_m2", "m^2"),
        ("_m4", "m^4"),
        ("_mm", "mm"),
        ("_kg", "kg"),
        ("_hz", "Hz"),
        ("_db", "dB"),
        ("_m", "m"),
        ("_s", "s"),
    ];
    UNITS
        .iter()
        .find(|(suffix, _)| key.ends_with(suffix))
        .map(|(_, u)| *u)
}

/// Doc comments wrap their lines; a description is one line (a blank line between
/// paragraphs stays).
fn one_line_descriptions(v: &mut Value) {
    match v {
        Value::Object(m) => {
            if let Some(Value::String(d)) = m.get_mut("description") {
                *d = d
                    .split("\n\n")
                    .map(|p| p.split_whitespace().collect::<Vec<_>>().join(" "))
                    .collect::<Vec<_>>()
                    .join("\n\n");
            }
            m.values_mut().for_each(one_line_descriptions);
        }
        Value::Array(a) => a.iter_mut().for_each(one_line_descriptions),
        _ => {}
    }
}

/// `x-unit` on every property whose name carries a unit.
fn add_units(v: &mut Value) {
    match v {
        Value::Object(m) => {
            if let Some(Value::Object(props)) = m.get_mut("properties") {
                for (k, p) in props.iter_mut() {
                    if let (Some(u), Value::Object(pm)) = (unit_of(k), &mut *p) {
                        pm.insert("x-unit".into(), u.into());
                    }
                }
            }
            for (_, c) in m.iter_mut() {
                add_units(c);
            }
        }
        Value::Array(a) => a.iter_mut().for_each(add_units),
        _ => {}
    }
}

/// `#/$defs/Name` resolved in `root`.
fn resolve<'a>(root: &'a Value, s: &'a Value) -> &'a Value {
    let mut s = s;
    for _ in 0..16 {
        match s.get("$ref").and_then(Value::as_str) {
            Some(r) => match r
                .strip_prefix("#/$defs/")
                .and_then(|n| root["$defs"].get(n))
            {
                Some(t) => s = t,
                None => return s,
            },
            None => return s,
        }
    }
    s
}

/// The `kind` of a table, if it has one.
fn kind_of(t: &toml::Table) -> Option<&str> {
    t.get("kind").and_then(toml::Value::as_str)
}

/// The subschema of `s` for a value of this `kind`: through `$ref`, and for a choice
/// (`oneOf`, `anyOf`) the alternative whose `kind` matches the table's, or the one that
/// is not `null`.
pub fn for_kind<'a>(root: &'a Value, s: &'a Value, kind: Option<&str>) -> &'a Value {
    let s = resolve(root, s);
    let alternatives = s
        .get("oneOf")
        .or_else(|| s.get("anyOf"))
        .and_then(Value::as_array);
    let Some(alts) = alternatives else { return s };
    let alts: Vec<&Value> = alts.iter().map(|a| resolve(root, a)).collect();
    if let Some(kind) = kind {
        if let Some(a) = alts
            .iter()
            .find(|a| a["properties"]["kind"]["const"].as_str() == Some(kind))
        {
            return a;
        }
    }
    let not_null: Vec<&&Value> = alts.iter().filter(|a| a["type"] != "null").collect();
    match not_null[..] {
        [one] => for_kind(root, one, kind),
        _ => s,
    }
}

/// A bound as it is written in a message: integers without a point.
fn bound(v: &Value) -> String {
    match v.as_f64() {
        Some(x) if x.fract() == 0.0 && x.abs() < 1e15 => format!("{}", x as i64),
        Some(x) => crate::format::value_text(&x.to_string()).into_owned(),
        None => v.to_string(),
    }
}

/// What the range of `s` allows, in words ("must be > 0", "must be 1 to 16", "must be
/// at least 0.1 Hz"), with the unit of `key`; None when it has no range.
pub fn range_text(s: &Value, key: &str) -> Option<String> {
    let (lo, lo_open) = match (s.get("minimum"), s.get("exclusiveMinimum")) {
        (_, Some(x)) => (Some(x), true),
        (Some(x), None) => (Some(x), false),
        _ => (None, false),
    };
    let (hi, hi_open) = match (s.get("maximum"), s.get("exclusiveMaximum")) {
        (_, Some(x)) => (Some(x), true),
        (Some(x), None) => (Some(x), false),
        _ => (None, false),
    };
    let integer = s["type"] == "integer";
    // An unsigned integer's minimum of 0 and maximum of 2^64 say nothing a user needs.
    let lo = lo.filter(|x| !(integer && !lo_open && x.as_f64() == Some(0.0)));
    let hi = hi.filter(|x| !(integer && x.as_f64().is_some_and(|h| h >= 1.8e19)));
    let unit = match unit_of(key.rsplit('.').next().unwrap_or(key)) {
        Some(u) => format!(" {u}"),
        None => String::new(),
    };
    let zero = |x: &Value| x.as_f64() == Some(0.0);
    Some(match (lo, hi) {
        (None, None) => return None,
        (Some(l), None) if lo_open => format!("must be > {}", bound(l)),
        (Some(l), None) if zero(l) => "must be >= 0".to_string(),
        (Some(l), None) => format!("must be at least {}{unit}", bound(l)),
        (None, Some(h)) if hi_open => format!("must be less than {}{unit}", bound(h)),
        (None, Some(h)) => format!("must be at most {}{unit}", bound(h)),
        (Some(l), Some(h)) if !lo_open && !hi_open => {
            format!("must be {} to {}{unit}", bound(l), bound(h))
        }
        (Some(l), Some(h)) => format!(
            "must be {} {} and {} {}{unit}",
            if lo_open { ">" } else { ">=" },
            bound(l),
            if hi_open { "less than" } else { "at most" },
            bound(h)
        ),
    })
}

fn in_range(s: &Value, x: f64) -> bool {
    let f = |k: &str| s.get(k).and_then(Value::as_f64);
    f("minimum").is_none_or(|m| x >= m)
        && f("exclusiveMinimum").is_none_or(|m| x > m)
        && f("maximum").is_none_or(|m| x <= m)
        && f("exclusiveMaximum").is_none_or(|m| x < m)
}

/// Every value of `value` (a file's contents, written out by serde as TOML, which keeps
/// a NaN or an infinity) outside the range its key declares in `root`, or not finite:
/// one error each, keyed by its dotted path.
pub fn check_ranges<T: serde::Serialize>(root: &Value, value: &T) -> Vec<Finding> {
    let mut out = Vec::new();
    match toml::Value::try_from(value) {
        Ok(v) => walk(root, root, &v, "", &mut out),
        // Never seen: every input type writes out as TOML. Not a silent pass, though.
        Err(e) => out.push(Finding {
            severity: Severity::Error,
            key: String::new(),
            value: String::new(),
            message: format!("the file's values could not be checked against their ranges: {e}"),
        }),
    }
    out
}

fn walk(root: &Value, s: &Value, value: &toml::Value, key: &str, out: &mut Vec<Finding>) {
    let kind = match value {
        toml::Value::Table(t) => kind_of(t),
        _ => None,
    };
    let s = for_kind(root, s, kind);
    let why = s.get("x-why").and_then(Value::as_str);
    let mut err = |value: String, message: String| {
        let message = match why {
            Some(w) => format!("{message}: {w}"),
            None => message,
        };
        out.push(Finding {
            severity: Severity::Error,
            key: key.to_string(),
            value,
            message,
        });
    };
    let number = match value {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    match value {
        _ if number.is_some_and(|x| !x.is_finite()) => out.push(Finding {
            severity: Severity::Error,
            key: key.to_string(),
            value: number.unwrap_or(f64::NAN).to_string(),
            message: "must be a finite number".into(),
        }),
        toml::Value::Float(x) if !in_range(s, *x) => {
            err(x.to_string(), range_text(s, key).unwrap_or_default())
        }
        toml::Value::Integer(i) if !in_range(s, *i as f64) => {
            err(i.to_string(), range_text(s, key).unwrap_or_default())
        }
        toml::Value::String(t)
            if s.get("minLength")
                .and_then(Value::as_u64)
                .is_some_and(|m| (t.chars().count() as u64) < m) =>
        {
            err("\"\"".into(), "must not be empty".into())
        }
        toml::Value::Array(items) => {
            let n = items.len() as u64;
            if let Some(min) = s.get("minItems").and_then(Value::as_u64).filter(|m| n < *m) {
                err(
                    "[]".into(),
                    format!(
                        "list at least {min} entr{}",
                        if min == 1 { "y" } else { "ies" }
                    ),
                );
            }
            if let Some(max) = s.get("maxItems").and_then(Value::as_u64).filter(|m| n > *m) {
                err(
                    format!("{n} entries"),
                    format!("list at most {max} entries"),
                );
            }
            if let Some(item) = s.get("items") {
                for (i, v) in items.iter().enumerate() {
                    walk(root, item, v, &format!("{key}[{i}]"), out);
                }
            }
        }
        toml::Value::Table(m) => {
            let props = s.get("properties").and_then(Value::as_object);
            for (k, v) in m {
                if let Some(p) = props.and_then(|p| p.get(k)) {
                    let sub = if key.is_empty() {
                        k.clone()
                    } else {
                        format!("{key}.{k}")
                    };
                    walk(root, p, v, &sub, out);
                }
            }
        }
        _ => {}
    }
}

/// The keys of a table's schema, in declaration order, with their schemas.
pub fn properties<'a>(root: &'a Value, s: &'a Value) -> Vec<(&'a str, &'a Value)> {
    let s = resolve(root, s);
    s.get("properties")
        .and_then(Value::as_object)
        .map(|m: &Map<String, Value>| m.iter().map(|(k, v)| (k.as_str(), v)).collect())
        .unwrap_or_default()
}

/// A schema's description on one line.
pub fn description(s: &Value) -> String {
    s.get("description")
        .and_then(Value::as_str)
        .unwrap_or("")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// What a key allows beyond its type, in a few words: its range, or its set of
/// values ("discrete" or "smeared").
pub fn allowed(root: &Value, s: &Value) -> Option<String> {
    let s = resolve(root, s);
    if let Some(r) = range_text(s, "") {
        return Some(r.trim_start_matches("must be ").to_string());
    }
    let consts: Vec<String> = s
        .get("oneOf")
        .or_else(|| s.get("anyOf"))
        .and_then(Value::as_array)
        .map(|alts| {
            alts.iter()
                .filter_map(|a| {
                    let a = resolve(root, a);
                    a.get("const")
                        .or_else(|| a.get("properties")?.get("kind")?.get("const"))
                        .map(|c| c.to_string())
                })
                .collect()
        })
        .or_else(|| {
            s.get("enum")
                .and_then(Value::as_array)
                .map(|e| e.iter().map(|c| c.to_string()).collect())
        })
        .unwrap_or_default();
    match consts.len() {
        0 => None,
        _ => Some(format!("one of {}", consts.join(", "))),
    }
}

/// The unit and the allowed values of a key, as a comment's tail: "[kg; > 0]".
fn tail(root: &Value, key: &str, s: &Value) -> String {
    let parts: Vec<String> = unit_of(key)
        .map(str::to_string)
        .into_iter()
        .chain(allowed(root, s))
        .collect();
    if parts.is_empty() {
        String::new()
    } else {
        format!(" [{}]", parts.join("; "))
    }
}

/// `text` as comment lines of at most 90 characters; a `[...]` tail stays in one piece.
fn comment(out: &mut String, text: &str) {
    let (body, tail) = match text.rfind(" [") {
        Some(i) if text.ends_with(']') => (&text[..i], Some(&text[i + 1..])),
        _ => (text, None),
    };
    let words = body
        .split_whitespace()
        .map(str::to_string)
        .chain(tail.map(str::to_string));
    let mut line = String::from("#");
    for w in words {
        if line.len() + 1 + w.len() > 90 && line.len() > 1 {
            out.push_str(&line);
            out.push('\n');
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(&w);
    }
    if line.len() > 1 {
        out.push_str(&line);
        out.push('\n');
    }
}

/// A value as a TOML scenario author writes it: floats in the shortest form that reads
/// back to the same number (`6e6`, `8e-6`, `0.00125`, `21200.0`).
pub fn toml_value(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => {
            let plain = format!("{x:?}");
            let sci = format!("{x:e}");
            if x.is_finite()
                && (x.abs() >= 1e5 || (x.abs() < 1e-3 && *x != 0.0))
                && sci.len() < plain.len()
            {
                sci
            } else {
                plain
            }
        }
        toml::Value::Array(a) => format!(
            "[{}]",
            a.iter().map(toml_value).collect::<Vec<_>>().join(", ")
        ),
        toml::Value::Table(t) => format!(
            "{{ {} }}",
            t.iter()
                .map(|(k, v)| format!("{k} = {}", toml_value(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        v => v.to_string(),
    }
}

/// `s` if it is a choice of tables by `kind`.
fn choice_of<'a>(root: &'a Value, s: &'a Value) -> Option<&'a Value> {
    let s = resolve(root, s);
    s.get("oneOf")
        .and_then(Value::as_array)
        .is_some_and(|alts| {
            alts.iter()
                .all(|a| resolve(root, a)["properties"]["kind"]["const"].is_string())
        })
        .then_some(s)
}

fn is_table(v: &toml::Value) -> bool {
    matches!(v, toml::Value::Table(_))
}

fn is_table_array(v: &toml::Value) -> bool {
    matches!(v, toml::Value::Array(a) if !a.is_empty() && a.iter().all(is_table))
}

/// The value of `default` as a TOML file in which every key is written out (or, for an
/// optional key, commented out with an example) under its description, unit and range,
/// from the schema `root`: the `trackdyn init` templates.
pub fn template<T: serde::Serialize>(root: &Value, default: &T, header: &str) -> String {
    let table = toml::Table::try_from(default).unwrap_or_default();
    let mut out = String::new();
    comment(&mut out, header);
    comment(&mut out, &description(root));
    comment(
        &mut out,
        "Units are in the key names; [brackets] give a key's unit and what it allows.",
    );
    out.push('\n');
    write_table(&mut out, root, root, None, &table, "");
    while out.ends_with("\n\n") {
        out.pop();
    }
    out
}

/// The keys of table `t` (schema `s`) and its sub-tables; `kinds` is the choice of
/// tables by `kind` that `s` was chosen from, if it was.
fn write_table(
    out: &mut String,
    root: &Value,
    s: &Value,
    kinds: Option<&Value>,
    t: &toml::Table,
    path: &str,
) {
    let props = properties(root, s);
    let prop = |k: &str| props.iter().find(|(n, _)| *n == k).map(|(_, p)| *p);
    // The keys of this table first, then the optional ones left out, then sub-tables.
    for (k, v) in t.iter().filter(|(_, v)| !is_table(v) && !is_table_array(v)) {
        let p = prop(k).unwrap_or(&Value::Null);
        let d = match (k.as_str(), kinds) {
            ("kind", Some(choice)) => format!(
                "The kind: {}{}",
                allowed(root, choice).unwrap_or_default(),
                match description(s) {
                    d if d.is_empty() => String::new(),
                    d => format!("; this one: {d}"),
                }
            ),
            _ => format!("{}{}", description(p), tail(root, k, p)),
        };
        comment(out, &d);
        out.push_str(&format!("{k} = {}\n", toml_value(v)));
    }
    for (k, p) in &props {
        if t.contains_key(*k) {
            continue;
        }
        let Some(example) = p.get("examples").and_then(|e| e.get(0)) else {
            continue;
        };
        let d = description(p);
        comment(out, &format!("{d}{}", tail(root, k, p)));
        let ex = toml::Value::try_from(example).map(|v| toml_value(&v));
        out.push_str(&format!(
            "# {k} = {}\n",
            ex.unwrap_or_else(|_| example.to_string())
        ));
    }
    write_sub_tables(out, root, &props, t, path);
}

/// The tables and arrays of tables in `t`, each under its header.
fn write_sub_tables(
    out: &mut String,
    root: &Value,
    props: &[(&str, &Value)],
    t: &toml::Table,
    path: &str,
) {
    let prop = |k: &str| props.iter().find(|(n, _)| *n == k).map(|(_, p)| *p);
    for (k, v) in t.iter() {
        let p = prop(k).unwrap_or(&Value::Null);
        let full = if path.is_empty() {
            k.clone()
        } else {
            format!("{path}.{k}")
        };
        match v {
            toml::Value::Table(sub) => {
                if !out.ends_with("\n\n") {
                    out.push('\n');
                }
                let sub_s = for_kind(root, p, kind_of(sub));
                let choice = choice_of(root, p);
                let d = [
                    description(p),
                    description(resolve(root, p)),
                    description(sub_s),
                ]
                .into_iter()
                .find(|d| !d.is_empty())
                .unwrap_or_default();
                comment(out, &d);
                out.push_str(&format!("[{full}]\n"));
                write_table(out, root, sub_s, choice, sub, &full);
            }
            toml::Value::Array(items) if is_table_array(v) => {
                let item_s = resolve(root, p).get("items").unwrap_or(&Value::Null);
                out.push('\n');
                comment(out, &description(p));
                for (i, item) in items.iter().enumerate() {
                    let toml::Value::Table(it) = item else {
                        continue;
                    };
                    let s = for_kind(root, item_s, kind_of(it));
                    let choice = choice_of(root, item_s);
                    if i > 0 {
                        out.push('\n');
                    }
                    if choice.is_none() && i == 0 {
                        comment(out, &description(s));
                    }
                    out.push_str(&format!("[[{full}]]\n"));
                    write_table(out, root, s, choice, it, &full);
                }
            }
            _ => {}
        }
    }
    // Arrays of tables by `kind` that the default leaves empty: one commented example
    // of each kind, from the keys' defaults and examples.
    for (k, p) in props {
        let rp = resolve(root, p);
        let Some(choice) = rp.get("items").and_then(|i| choice_of(root, i)) else {
            continue;
        };
        if t.contains_key(*k) {
            continue;
        }
        let full = if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        };
        out.push('\n');
        comment(
            out,
            &format!("{} Examples, one of each kind:", description(p)),
        );
        for alt in choice["oneOf"].as_array().into_iter().flatten() {
            let alt = resolve(root, alt);
            out.push_str("#\n");
            comment(out, &description(alt));
            out.push_str(&format!("# [[{full}]]\n"));
            let kind = &alt["properties"]["kind"]["const"];
            out.push_str(&format!("# kind = {kind}\n"));
            for (name, q) in properties(root, alt)
                .into_iter()
                .filter(|(n, _)| *n != "kind")
            {
                let value = q
                    .get("default")
                    .filter(|d| !d.is_null())
                    .or_else(|| q.get("examples").and_then(|e| e.get(0)));
                if let Some(v) = value.and_then(|v| toml::Value::try_from(v).ok()) {
                    let line = format!("# {name} = {}", toml_value(&v));
                    out.push_str(&format!("{line:<32}#{}\n", tail(root, name, q)));
                }
            }
        }
    }
}

/// One row of the parameter reference: dotted key (with `[]` for an array's entries and
/// the `kind` it belongs to), default, unit, what it allows, description with source.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyRow {
    pub key: String,
    pub default: String,
    pub unit: String,
    pub allowed: String,
    pub description: String,
}

/// Every key of the schema `root`, in the order of `default` where it has them, with the
/// defaults of `default`.
pub fn key_rows<T: serde::Serialize>(root: &Value, default: &T) -> Vec<KeyRow> {
    let table = toml::Value::Table(toml::Table::try_from(default).unwrap_or_default());
    let mut rows = Vec::new();
    rows_of(root, root, Some(&table), "", "", &mut rows);
    rows
}

fn rows_of(
    root: &Value,
    s: &Value,
    default: Option<&toml::Value>,
    path: &str,
    variant: &str,
    rows: &mut Vec<KeyRow>,
) {
    let s = resolve(root, s);
    if choice_of(root, s).is_some() {
        return choice_rows(root, s, default, path, rows);
    }
    let props = properties(root, s);
    // The default's keys in its order, then the others (optional ones left out).
    let mut names: Vec<&str> = Vec::new();
    if let Some(toml::Value::Table(t)) = default {
        names.extend(
            t.keys()
                .map(String::as_str)
                .filter(|k| props.iter().any(|(n, _)| n == k)),
        );
    }
    let rest: Vec<&str> = props
        .iter()
        .map(|(n, _)| *n)
        .filter(|n| !names.contains(n))
        .collect();
    names.extend(rest);
    for name in names {
        let p = props
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, p)| *p)
            .unwrap_or(&Value::Null);
        let key = if path.is_empty() {
            name.to_string()
        } else {
            format!("{path}.{name}")
        };
        let d = match default {
            Some(toml::Value::Table(t)) => t.get(name),
            _ => None,
        };
        let rp = resolve(root, p);
        let is_object = |x: &Value| {
            x["type"] == "object" || x.get("oneOf").is_some_and(|o| o[0]["type"] == "object")
        };
        if is_object(rp) {
            rows_of(root, p, d, &key, "", rows);
        } else if let Some(it) = rp
            .get("items")
            .map(|i| resolve(root, i))
            .filter(|i| is_object(i))
        {
            rows.push(KeyRow {
                key: format!("{key}{variant}"),
                default: match d {
                    Some(toml::Value::Array(a)) => format!("{} entries", a.len()),
                    _ => "none".into(),
                },
                unit: String::new(),
                allowed: allowed(root, rp).unwrap_or_default(),
                description: description(p),
            });
            rows_of(root, it, None, &format!("{key}[]"), "", rows);
        } else {
            let required = s["required"]
                .as_array()
                .is_some_and(|r| r.iter().any(|x| x == name));
            rows.push(key_row(
                root,
                p,
                d,
                required,
                &format!("{key}{variant}"),
                name,
            ));
        }
    }
}

/// The rows of a choice of tables by `kind`: each alternative's keys, the default's
/// first; each alternative's description on its `kind` row.
fn choice_rows(
    root: &Value,
    s: &Value,
    default: Option<&toml::Value>,
    path: &str,
    rows: &mut Vec<KeyRow>,
) {
    let kind_of = |a: &Value| {
        a["properties"]["kind"]["const"]
            .as_str()
            .map(str::to_string)
    };
    let dkind = default.and_then(|d| d.get("kind")).and_then(|k| k.as_str());
    let mut order: Vec<&Value> = s["oneOf"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|a| resolve(root, a))
        .collect();
    order.sort_by_key(|a| kind_of(a).as_deref() != dkind);
    for a in order {
        let kind = kind_of(a).unwrap_or_default();
        let d = default.filter(|_| Some(kind.as_str()) == dkind);
        let mut a = a.clone();
        if let Some(desc) = a.get("description").cloned() {
            a["properties"]["kind"]["description"] = desc;
        }
        rows_of(root, &a, d, path, &format!(" (kind = \"{kind}\")"), rows);
    }
}

/// The row of one key (schema `p`, default `d` where the default file has it).
fn key_row(
    root: &Value,
    p: &Value,
    d: Option<&toml::Value>,
    required: bool,
    key: &str,
    name: &str,
) -> KeyRow {
    let rp = resolve(root, p);
    let constant = rp.get("const").or_else(|| p.get("const"));
    let default = match d {
        Some(v) => toml_value(v),
        None if constant.is_some() => constant.map(|c| c.to_string()).unwrap_or_default(),
        None => match rp.get("default").or_else(|| p.get("default")) {
            Some(Value::Null) | None if required => "required".into(),
            Some(Value::Null) | None => "omitted".into(),
            Some(v) => toml::Value::try_from(v)
                .map(|v| toml_value(&v))
                .unwrap_or_else(|_| v.to_string()),
        },
    };
    KeyRow {
        key: key.to_string(),
        default,
        unit: unit_of(name).unwrap_or("").to_string(),
        allowed: allowed(root, p).unwrap_or_default(),
        description: [description(p), description(rp)]
            .into_iter()
            .find(|d| !d.is_empty())
            .unwrap_or_default(),
    }
}

/// The parameter reference as a Markdown table.
pub fn reference_table<T: serde::Serialize>(root: &Value, default: &T) -> String {
    let mut out = String::from(
        "| key | default | unit | allowed | description and source |\n|---|---|---|---|---|\n",
    );
    for r in key_rows(root, default) {
        let cell = |s: &str| s.replace('|', "\\|");
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            cell(&r.key),
            cell(&r.default),
            cell(&r.unit),
            cell(&r.allowed),
            cell(&r.description)
        ));
    }
    out
}
