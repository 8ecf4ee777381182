//! Reading a TOML document (a scenario or a study) into its typed form, with every
//! problem reported the way rustc and cargo report theirs: `file:line:column`, the
//! offending line with a caret under the key or value, the key's dotted path, and for
//! an unknown key or value the nearest valid one (`did you mean speed_km_h?`).
//!
//! All problems of a document are reported at once where the reader can go on: a
//! TOML syntax error stops nothing but the parser (it recovers and reports the next),
//! and a key of the wrong type or an unknown key is reported and then left out, so
//! that the keys after it are checked too. A `--set` override that is wrong is named
//! as the override (`--set run.speed_km_h=fast: expected a number, found a string`),
//! not as a line of the merged document.

use std::ops::Range;
use std::sync::Arc;

use annotate_snippets::{AnnotationKind, Group, Level, Renderer, Snippet};
use serde::de::DeserializeOwned;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::validate::{Finding, Severity};

/// Where a problem is in a document: its text, the byte span, and line and column (1-based).
#[derive(Clone, Debug)]
pub struct Location {
    source: Arc<str>,
    pub span: Range<usize>,
    pub line: usize,
    pub column: usize,
}

impl Location {
    fn new(source: &Arc<str>, span: Range<usize>) -> Self {
        let boundary = |mut i: usize| {
            i = i.min(source.len());
            while !source.is_char_boundary(i) {
                i -= 1;
            }
            i
        };
        let (start, end) = (boundary(span.start), boundary(span.end));
        let span = start..end;
        let before = &source[..start];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = source[line_start..start].chars().count() + 1;
        Location {
            source: source.clone(),
            span: start..span.end.clamp(start, source.len()),
            line,
            column,
        }
    }
}

/// One problem of an input, with what it takes to show it.
#[derive(Clone, Debug)]
pub struct Diagnostic {
    pub severity: Severity,
    /// The problem, without the key: "unknown key `sped_km_h`", "must be > 0".
    pub message: String,
    /// The dotted path of the key, where there is one (`run.speed_km_h`).
    pub key: Option<String>,
    /// The file or embedded scenario's name, or the `--set` override.
    pub origin: String,
    /// Where in the file, when the key is written there.
    pub location: Option<Location>,
    /// A suggestion (`did you mean `speed_km_h`?`).
    pub help: Option<String>,
}

impl Diagnostic {
    fn error(origin: &str, key: Option<String>, message: String) -> Self {
        Diagnostic {
            severity: Severity::Error,
            message,
            key,
            origin: origin.to_string(),
            location: None,
            help: None,
        }
    }

    /// One line: `origin:line:column: error: key: message (help)`.
    pub fn one_line(&self) -> String {
        let mut s = self.origin.clone();
        if let Some(l) = &self.location {
            s += &format!(":{}:{}", l.line, l.column);
        }
        if !s.is_empty() {
            s += ": ";
        }
        if let Some(k) = &self.key {
            s += &format!("{k}: ");
        }
        s += &self.message;
        if let Some(h) = &self.help {
            s += &format!(" ({h})");
        }
        s
    }

    /// The rustc-style block: title, `--> file:line:column`, the line with a caret, the
    /// key and the help as notes.
    pub fn render(&self) -> String {
        let level = match self.severity {
            Severity::Error => Level::ERROR,
            Severity::Warning => Level::WARNING,
        };
        let title = match (&self.key, &self.location) {
            (_, Some(_)) => self.message.clone(),
            (Some(k), None) if self.origin.is_empty() => format!("{k}: {}", self.message),
            (None, None) if self.origin.is_empty() => self.message.clone(),
            (Some(k), None) => format!("{}: {k}: {}", self.origin, self.message),
            (None, None) => format!("{}: {}", self.origin, self.message),
        };
        let mut group = Group::with_title(level.primary_title(title));
        if let Some(l) = &self.location {
            // The suggestion goes under the caret, where the eye already is.
            let label = self.help.clone().unwrap_or_default();
            group = group.element(
                Snippet::source(&*l.source)
                    .path(self.origin.as_str())
                    .annotation(AnnotationKind::Primary.span(l.span.clone()).label(label)),
            );
            if let Some(k) = &self.key {
                group = group.element(Level::NOTE.message(format!("key: {k}")));
            }
        }
        if let Some(h) = &self.help {
            if self.location.is_none() {
                group = group.element(Level::HELP.message(h.as_str()));
            }
        }
        Renderer::plain().render(&[group]).to_string()
    }
}

/// Every diagnostic, rendered, a blank line between two.
pub fn render_all(d: &[Diagnostic]) -> String {
    d.iter()
        .map(Diagnostic::render)
        .collect::<Vec<_>>()
        .join("\n\n")
}

/// A path into a TOML document.
#[derive(Clone, Debug, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

fn dotted(path: &[Seg]) -> String {
    let mut s = String::new();
    for p in path {
        match p {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s += k;
            }
            Seg::Index(i) => s += &format!("[{i}]"),
        }
    }
    s
}

/// `a.b[2].c` as segments (the form `Finding::key` and `--set` keys are written in).
fn parse_dotted(key: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !name.is_empty() {
            out.push(Seg::Key(name.to_string()));
        }
        while let Some(r) = rest.strip_prefix('[') {
            let end = r.find(']').unwrap_or(r.len());
            if let Ok(i) = r[..end].parse() {
                out.push(Seg::Index(i));
            }
            rest = r.get(end + 1..).unwrap_or("");
        }
    }
    out
}

/// The spans of the key and of the value at `path` in the spanned document; the key's
/// span is that of the innermost key on the path (an array element has none of its own).
fn find_spans(doc: &Spanned<DeTable<'_>>, path: &[Seg]) -> Option<(Range<usize>, Range<usize>)> {
    let mut key_span = doc.span();
    let mut cur: Option<&Spanned<DeValue<'_>>> = None;
    let mut table: Option<&DeTable<'_>> = Some(doc.get_ref());
    for seg in path {
        match seg {
            Seg::Key(k) => {
                let t = table?;
                let (ks, v) = t
                    .iter()
                    .find(|(ks, _)| ks.get_ref().as_ref() == k.as_str())?;
                key_span = ks.span();
                cur = Some(v);
            }
            Seg::Index(i) => {
                let v = cur?;
                match v.get_ref() {
                    DeValue::Array(a) => {
                        let e = a.get(*i)?;
                        key_span = e.span();
                        cur = Some(e);
                    }
                    _ => return None,
                }
            }
        }
        table = match cur.map(|v| v.get_ref()) {
            Some(DeValue::Table(t)) => Some(t),
            _ => None,
        };
    }
    let value_span = cur.map_or(key_span.clone(), |v| v.span());
    Some((key_span, value_span))
}

/// Remove the value at `path` from `table`; false if it is not there.
fn remove_at(table: &mut toml::Table, path: &[Seg]) -> bool {
    fn in_value(v: &mut toml::Value, path: &[Seg]) -> bool {
        match (path, v) {
            ([], _) => false,
            ([Seg::Key(k)], toml::Value::Table(t)) => t.remove(k).is_some(),
            ([Seg::Index(i)], toml::Value::Array(a)) if *i < a.len() => {
                a.remove(*i);
                true
            }
            ([Seg::Key(k), rest @ ..], toml::Value::Table(t)) => {
                t.get_mut(k).is_some_and(|v| in_value(v, rest))
            }
            ([Seg::Index(i), rest @ ..], toml::Value::Array(a)) => {
                a.get_mut(*i).is_some_and(|v| in_value(v, rest))
            }
            _ => false,
        }
    }
    match path {
        [Seg::Key(k)] => table.remove(k).is_some(),
        [Seg::Key(k), rest @ ..] => table.get_mut(k).is_some_and(|v| in_value(v, rest)),
        _ => false,
    }
}

/// Set the value at `path` in `t`, as if the file wrote out every default: a table (or
/// an array of tables) on the path that the file leaves out is first copied from
/// `defaults` (the document's defaults, written out), so `--set irregularity.seed=5`
/// works on a file without `[irregularity]`. An index (`spectra[1].a`) walks into an
/// array element that exists. Setting a `kind` to another kind than the table has
/// starts the table afresh: its other keys belonged to the old kind.
fn set_path(
    t: &mut toml::Table,
    defaults: &toml::Table,
    path: &[Seg],
    value: toml::Value,
) -> Result<(), String> {
    let mut root = toml::Value::Table(std::mem::take(t));
    let result = set_in(&mut root, defaults, path, value);
    if let toml::Value::Table(back) = root {
        *t = back;
    }
    result
}

fn set_in(
    root: &mut toml::Value,
    defaults: &toml::Table,
    path: &[Seg],
    value: toml::Value,
) -> Result<(), String> {
    let Some((last, parents)) = path.split_last() else {
        return Err("the key is empty".into());
    };
    // The value at the cursor (the document's root at the start), and the defaults
    // beside it.
    let mut cur: &mut toml::Value = root;
    let mut def: Option<&toml::Value> = None;
    let mut def_table = Some(defaults);
    let mut walked: Vec<Seg> = Vec::new();
    for seg in parents {
        walked.push(seg.clone());
        match seg {
            Seg::Key(k) => {
                let toml::Value::Table(table) = cur else {
                    return Err(format!(
                        "`{}` is a value, not a table",
                        dotted(&walked[..walked.len() - 1])
                    ));
                };
                let d = def_table.and_then(|dt| dt.get(k));
                let entry = table.entry(k.clone()).or_insert_with(|| match d {
                    Some(v @ (toml::Value::Table(_) | toml::Value::Array(_))) => v.clone(),
                    _ => toml::Value::Table(toml::Table::new()),
                });
                if !matches!(entry, toml::Value::Table(_) | toml::Value::Array(_)) {
                    return Err(format!("`{}` is a value, not a table", dotted(&walked)));
                }
                def = d;
                cur = entry;
            }
            Seg::Index(i) => {
                let toml::Value::Array(a) = cur else {
                    return Err(format!(
                        "`{}` is not an array",
                        dotted(&walked[..walked.len() - 1])
                    ));
                };
                let n = a.len();
                let Some(e) = a.get_mut(*i) else {
                    return Err(index_error(&walked[..walked.len() - 1], *i, n));
                };
                def = match def {
                    Some(toml::Value::Array(d)) => d.get(*i),
                    _ => None,
                };
                cur = e;
            }
        }
        def_table = match def {
            Some(toml::Value::Table(dt)) => Some(dt),
            _ => None,
        };
    }
    match (last, cur) {
        (Seg::Key(k), toml::Value::Table(table)) if !k.is_empty() => {
            if k == "kind" && table.get("kind").is_some_and(|old| *old != value) {
                table.clear();
            }
            table.insert(k.clone(), value);
            Ok(())
        }
        (Seg::Index(i), toml::Value::Array(a)) => {
            let n = a.len();
            match a.get_mut(*i) {
                Some(e) => {
                    *e = value;
                    Ok(())
                }
                None => Err(index_error(parents, *i, n)),
            }
        }
        (Seg::Key(k), _) if k.is_empty() => Err("the key is empty".into()),
        (Seg::Key(_), _) => Err(format!("`{}` is not a table", dotted(parents))),
        (Seg::Index(_), _) => Err(format!("`{}` is not an array", dotted(parents))),
    }
}

/// An index past the end of an array, named with the array's length.
fn index_error(array: &[Seg], i: usize, n: usize) -> String {
    format!(
        "`{}` has {n} element{}, so there is no [{i}] (indices count from 0)",
        dotted(array),
        if n == 1 { "" } else { "s" }
    )
}

/// The names in backquotes of serde's "unknown field `x`, expected one of `a`, `b`".
fn quoted(s: &str) -> Vec<&str> {
    s.split('`').skip(1).step_by(2).collect()
}

/// The nearest of `allowed` to `got`, if it is near enough to be a slip.
pub fn nearest<'a>(got: &str, allowed: &[&'a str]) -> Option<&'a str> {
    allowed
        .iter()
        .map(|a| (strsim::damerau_levenshtein(got, a), *a))
        .filter(|(d, a)| *d <= (a.len().max(got.len()) / 3).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, a)| a)
}

/// serde's wording of a type mismatch in words a scenario author uses.
fn humanise(msg: &str) -> String {
    let Some(rest) = msg
        .strip_prefix("invalid type: ")
        .or_else(|| msg.strip_prefix("invalid value: "))
    else {
        return msg.to_string();
    };
    let Some((found, expected)) = rest.split_once(", expected ") else {
        return msg.to_string();
    };
    let expected = match expected {
        "f64" | "f32" => "a number".to_string(),
        "u64" | "u32" | "usize" | "u16" | "u8" => "a whole number, 0 or more".to_string(),
        "i64" | "i32" | "isize" => "a whole number".to_string(),
        "a boolean" | "bool" => "true or false".to_string(),
        "a string" => "a string (in quotes)".to_string(),
        "a sequence" => "an array ([...])".to_string(),
        "string only" => "a name in quotes".to_string(),
        e if e.starts_with("struct ") || e.starts_with("a map") => "a table".to_string(),
        e => e.to_string(),
    };
    let found = match found {
        f if f.starts_with("string ") => format!("the string {}", &f["string ".len()..]),
        f if f.starts_with("floating point ") => {
            format!("the number {}", &f["floating point ".len()..])
        }
        f if f.starts_with("integer ") => format!("the integer {}", &f["integer ".len()..]),
        "sequence" => "an array".to_string(),
        "map" => "a table".to_string(),
        f => f.to_string(),
    };
    if found == "unit variant" {
        // What toml hands an enum that is not a string; it says nothing of the value.
        return format!("expected {expected}");
    }
    format!("expected {expected}, found {found}")
}

/// One `--set key=value`, as given and as parsed.
struct Override {
    text: String,
    path: Vec<Seg>,
}

impl Override {
    /// Whether the key at `path` was written by this override.
    fn covers(&self, path: &[Seg]) -> bool {
        path.starts_with(&self.path) || self.path.starts_with(path)
    }
}

/// Parse `text` (named `origin` in messages), apply the `--set key=value` overrides and
/// deserialize it as a `T`, or return every problem found.
pub fn read_document<T: DeserializeOwned>(
    text: &str,
    origin: &str,
    sets: &[String],
) -> Result<T, Vec<Diagnostic>> {
    read_document_over(text, origin, sets, &toml::Table::new())
}

/// `read_document` for a document whose every table has defaults: `defaults` is
/// `T::default()` written out, and an override into a table the file leaves out acts
/// as if the file wrote that table's defaults.
pub fn read_document_with_defaults<T: DeserializeOwned + serde::Serialize + Default>(
    text: &str,
    origin: &str,
    sets: &[String],
) -> Result<T, Vec<Diagnostic>> {
    let defaults = toml::Table::try_from(T::default()).unwrap_or_default();
    read_document_over(text, origin, sets, &defaults)
}

fn read_document_over<T: DeserializeOwned>(
    text: &str,
    origin: &str,
    sets: &[String],
    defaults: &toml::Table,
) -> Result<T, Vec<Diagnostic>> {
    let source: Arc<str> = Arc::from(text);
    let (doc, mut table) = parse_table(text, origin, &source)?;
    let overrides = apply_overrides(&mut table, defaults, sets)?;
    let mut found = Vec::new();
    let mut removed: Vec<Vec<Seg>> = Vec::new();
    for _ in 0..100 {
        let err = match serde_path_to_error::deserialize::<_, T>(toml::Value::Table(table.clone()))
        {
            Ok(v) if found.is_empty() => return Ok(v),
            Ok(_) => break,
            Err(e) => e,
        };
        let mut path: Vec<Seg> = Vec::new();
        for seg in err.path().iter() {
            match seg {
                serde_path_to_error::Segment::Map { key } => path.push(Seg::Key(key.clone())),
                serde_path_to_error::Segment::Seq { index } => path.push(Seg::Index(*index)),
                _ => {}
            }
        }
        let msg = err.inner().message().trim().to_string();
        let missing = msg.starts_with("missing field");
        if missing {
            let mut full = path.clone();
            full.push(Seg::Key(
                quoted(&msg).first().copied().unwrap_or("").to_string(),
            ));
            if removed.contains(&full) {
                // A consequence of a required key already reported and left out: leave
                // out the table that needs it too, and go on.
                if path.is_empty() || !remove_at(&mut table, &path) {
                    break;
                }
                removed.push(path);
                continue;
            }
        }
        let (message, help, at_key) = explain(&msg, &mut path);
        let key = (!path.is_empty()).then(|| dotted(&path));
        let mut d = match overrides.iter().rev().find(|o| o.covers(&path)) {
            // The override's own key goes without saying.
            Some(o) => Diagnostic::error(
                &format!("--set {}", o.text),
                key.filter(|_| o.path != path),
                message,
            ),
            None => {
                let mut d = Diagnostic::error(origin, key, message);
                // A table without a required key points at the table's own header; the
                // document itself has none.
                let whole_document = path.is_empty();
                if let Some((ks, vs)) = find_spans(&doc, &path).filter(|_| !whole_document) {
                    d.location = Some(Location::new(&source, if at_key { ks } else { vs }));
                }
                d
            }
        };
        d.help = help;
        if found
            .iter()
            .any(|f: &Diagnostic| f.one_line() == d.one_line())
        {
            break;
        }
        found.push(d);
        // Leave the offending key out (or the table that lacks a required key) and go on.
        if path.is_empty() || !remove_at(&mut table, &path) {
            break;
        }
        if !missing {
            removed.push(path);
        }
    }
    // In the order of the document; problems of overrides and defaults after them.
    found.sort_by_key(|d| d.location.as_ref().map_or(usize::MAX, |l| l.span.start));
    Err(found)
}

/// The document, spanned (for the places of problems) and as a table; or its syntax
/// errors, each with its place.
fn parse_table<'a>(
    text: &'a str,
    origin: &str,
    source: &Arc<str>,
) -> Result<(Spanned<DeTable<'a>>, toml::Table), Vec<Diagnostic>> {
    let (doc, syntax) = DeTable::parse_recoverable(text);
    if !syntax.is_empty() {
        return Err(syntax
            .iter()
            .map(|e| {
                let mut d =
                    Diagnostic::error(origin, None, format!("TOML syntax: {}", e.message().trim()));
                d.location = e.span().map(|s| Location::new(source, s));
                d
            })
            .collect());
    }
    match text.parse() {
        Ok(t) => Ok((doc, t)),
        Err(e) => {
            let e: toml::de::Error = e;
            let mut d = Diagnostic::error(origin, None, e.message().trim().to_string());
            d.location = e.span().map(|s| Location::new(source, s));
            Err(vec![d])
        }
    }
}

/// Apply the `--set key=value` overrides to `table`, each `kind` first: setting
/// another kind starts its table afresh, as the table's other keys belonged to the old
/// kind (`--set irregularity.kind="none"` on a file with a random irregularity).
fn apply_overrides(
    table: &mut toml::Table,
    defaults: &toml::Table,
    sets: &[String],
) -> Result<Vec<Override>, Vec<Diagnostic>> {
    let mut found = Vec::new();
    let mut overrides = Vec::new();
    let is_kind = |s: &String| {
        s.split_once('=')
            .is_some_and(|(k, _)| k.trim() == "kind" || k.trim().ends_with(".kind"))
    };
    let ordered = sets
        .iter()
        .filter(|s| is_kind(s))
        .chain(sets.iter().filter(|s| !is_kind(s)));
    for s in ordered {
        let origin = format!("--set {s}");
        let Some((k, v)) = s.split_once('=') else {
            found.push(Diagnostic::error(
                &origin,
                None,
                "expected dotted.key=value".into(),
            ));
            continue;
        };
        let path = parse_dotted(k.trim());
        // A value that is not TOML is taken as a string, so `--set name=fast` works.
        let value = match format!("x = {v}").parse::<toml::Table>() {
            Ok(mut t) => t
                .remove("x")
                .unwrap_or_else(|| toml::Value::String(v.into())),
            Err(_) => toml::Value::String(v.trim().to_string()),
        };
        match set_path(table, defaults, &path, value) {
            Ok(()) => overrides.push(Override {
                text: s.clone(),
                path,
            }),
            Err(m) => found.push(Diagnostic::error(&origin, None, m)),
        }
    }
    if found.is_empty() {
        Ok(overrides)
    } else {
        Err(found)
    }
}

/// serde's message `msg` about the key at `path` in a scenario author's words: the
/// message, a suggestion, and whether it points at the key (not its value). An
/// unknown key's name is added to `path`.
fn explain(msg: &str, path: &mut Vec<Seg>) -> (String, Option<String>, bool) {
    let names = quoted(msg);
    let got = names.first().copied().unwrap_or("");
    if msg.starts_with("unknown field") {
        if path.last() != Some(&Seg::Key(got.to_string())) {
            path.push(Seg::Key(got.to_string()));
        }
        let within = if path.len() > 1 {
            format!(" in `{}`", dotted(&path[..path.len() - 1]))
        } else {
            String::new()
        };
        let help = nearest(got, &names[1..])
            .map(|n| format!("did you mean `{n}`?"))
            .or_else(|| {
                (names.len() > 1).then(|| {
                    let keys: Vec<String> = names[1..].iter().map(|n| format!("`{n}`")).collect();
                    format!("the keys here are {}", keys.join(", "))
                })
            });
        (format!("unknown key `{got}`{within}"), help, true)
    } else if msg.starts_with("unknown variant") {
        let allowed: Vec<String> = names[1..].iter().map(|n| format!("\"{n}\"")).collect();
        let help = nearest(got, &names[1..]).map(|n| format!("did you mean \"{n}\"?"));
        (
            format!(
                "unknown value \"{got}\": allowed are {}",
                allowed.join(", ")
            ),
            help,
            false,
        )
    } else if msg.starts_with("missing field") {
        (format!("missing key `{got}`"), None, false)
    } else {
        (humanise(msg), None, false)
    }
}

/// The validation's findings (`key = value: what is allowed`), each pointing at its
/// key's value in the document where the file states it. A finding on a default value
/// or on an override keeps its one line.
pub fn locate_findings(
    findings: &[Finding],
    text: &str,
    origin: &str,
    sets: &[String],
) -> Vec<Diagnostic> {
    let source: Arc<str> = Arc::from(text);
    let doc = DeTable::parse(text).ok();
    let overridden: Vec<Vec<Seg>> = sets
        .iter()
        .filter_map(|s| s.split_once('=').map(|(k, _)| parse_dotted(k.trim())))
        .collect();
    findings
        .iter()
        .map(|f| {
            let path = parse_dotted(&f.key);
            let covered = overridden
                .iter()
                .any(|o| path.starts_with(o) || o.starts_with(&path));
            let location = match &doc {
                Some(doc) if !covered && !path.is_empty() => {
                    find_spans(doc, &path).map(|(_, value)| Location::new(&source, value))
                }
                _ => None,
            };
            Diagnostic {
                severity: f.severity,
                message: f.statement(),
                key: None,
                origin: if location.is_some() {
                    origin.to_string()
                } else {
                    String::new()
                },
                location,
                help: None,
            }
        })
        .collect()
}

/// The value at a dotted key (`irregularity.spectra[1].a`) of a document as JSON (a
/// scenario serialised), if it is there.
pub fn value_at<'a>(v: &'a serde_json::Value, key: &str) -> Option<&'a serde_json::Value> {
    let mut cur = v;
    for seg in parse_dotted(key) {
        cur = match seg {
            Seg::Key(k) => cur.as_object()?.get(&k)?,
            Seg::Index(i) => cur.as_array()?.get(i)?,
        };
    }
    Some(cur)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Doc {
        #[serde(default)]
        run: Run,
        #[serde(default)]
        list: Vec<Item>,
    }
    #[derive(serde::Deserialize, Debug, Default)]
    #[serde(deny_unknown_fields, default)]
    #[allow(dead_code)]
    struct Run {
        speed_km_h: f64,
        steps: u64,
        name: String,
    }
    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Item {
        a: f64,
    }

    fn errors(text: &str, sets: &[&str]) -> Vec<Diagnostic> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        read_document::<Doc>(text, "t.toml", &sets).unwrap_err()
    }

    #[test]
    fn unknown_key_with_place_and_suggestion() {
        let d = errors("[run]\nspeed_kmh = 3.0\n", &[]);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].key.as_deref(), Some("run.speed_kmh"));
        let l = d[0].location.as_ref().unwrap();
        assert_eq!((l.line, l.column), (2, 1));
        assert_eq!(d[0].help.as_deref(), Some("did you mean `speed_km_h`?"));
        let r = d[0].render();
        assert!(r.contains("--> t.toml:2:1"), "{r}");
        assert!(r.contains("^^^^^^^^^"), "{r}");
    }

    #[test]
    fn every_problem_at_once() {
        let d = errors(
            "[run]\nspeed_km_h = \"fast\"\nsteps = -1\nnmae = \"x\"\n[[list]]\na = true\n",
            &[],
        );
        let keys: Vec<_> = d.iter().map(|d| d.key.clone().unwrap()).collect();
        assert_eq!(
            keys,
            ["run.speed_km_h", "run.steps", "run.nmae", "list[0].a"],
            "{d:#?}"
        );
        assert_eq!(d[0].message, "expected a number, found the string \"fast\"");
        assert_eq!(d[3].location.as_ref().unwrap().line, 6);
    }

    #[test]
    fn an_override_is_named_as_the_override() {
        let d = errors("[run]\nsteps = 3\n", &["run.speed_km_h=fast"]);
        assert_eq!(d.len(), 1);
        assert_eq!(
            d[0].one_line(),
            "--set run.speed_km_h=fast: expected a number, found the string \"fast\""
        );
        assert!(d[0].location.is_none());
    }

    #[test]
    fn syntax_errors_have_their_place() {
        let d = errors("[run\nspeed_km_h = 3\n", &[]);
        let l = d[0].location.as_ref().unwrap();
        assert_eq!(l.line, 1);
        assert!(d[0].message.starts_with("TOML syntax"));
    }

    #[test]
    fn nearest_needs_a_near_name() {
        assert_eq!(
            nearest("sped_km_h", &["speed_km_h", "time_step_s"]),
            Some("speed_km_h")
        );
        assert_eq!(nearest("colour", &["speed_km_h", "time_step_s"]), None);
    }

    #[test]
    fn dotted_keys_round_trip() {
        let p = parse_dotted("track.mat.zones[1].start_m");
        assert_eq!(dotted(&p), "track.mat.zones[1].start_m");
    }

    #[test]
    fn findings_point_at_their_value() {
        let f = |key: &str| Finding {
            severity: Severity::Error,
            key: key.into(),
            value: "0".into(),
            message: "must be > 0".into(),
        };
        let text = "[run]\nspeed_km_h = 0.0\n[[list]]\na = 1.0\n[[list]]\na = 0.0\n";
        let d = locate_findings(
            &[
                f("run.speed_km_h"),
                f("list[1].a"),
                f("run.steps"),
                f("run.x"),
            ],
            text,
            "t.toml",
            &["run.x=0".into()],
        );
        let l = d[0].location.as_ref().unwrap();
        assert_eq!((l.line, l.column), (2, 14));
        assert_eq!(
            d[0].one_line(),
            "t.toml:2:14: run.speed_km_h = 0: must be > 0"
        );
        assert_eq!(d[1].location.as_ref().unwrap().line, 6);
        // A default value and an override keep the plain line.
        assert_eq!(d[2].one_line(), "run.steps = 0: must be > 0");
        assert!(d[2]
            .render()
            .starts_with("error: run.steps = 0: must be > 0"));
        assert!(d[3].location.is_none());
    }
}
