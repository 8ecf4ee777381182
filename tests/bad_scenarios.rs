//! Every file in tests/bad_scenarios/ is a scenario with one mistake, beside a
//! `.expected` file holding a fragment of the error it must produce (usually the
//! dotted key, or the line and column for parse errors). Each goes through the real
//! binary: exit code 2, the fragment on stderr, no panic, and no output directory.

use std::path::PathBuf;
use std::process::Command;

#[test]
fn every_bad_scenario_is_rejected_with_its_message() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 30, "only {} bad scenarios", files.len());
    let mut failures = Vec::new();
    for f in &files {
        let expected = std::fs::read_to_string(f.with_extension("expected"))
            .unwrap_or_else(|_| panic!("{} has no .expected file", f.display()));
        let expected = expected.trim();
        let out = std::env::temp_dir().join(format!(
            "trackdyn-bad-{}-{}",
            std::process::id(),
            f.file_stem().unwrap().to_string_lossy()
        ));
        let _ = std::fs::remove_dir_all(&out);
        let o = Command::new(env!("CARGO_BIN_EXE_trackdyn"))
            .arg("run")
            .arg(f)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let name = f.file_name().unwrap().to_string_lossy();
        if o.status.code() != Some(2) {
            failures.push(format!("{name}: exit {:?}, stderr: {err}", o.status.code()));
        } else if !err.contains(expected) {
            failures.push(format!("{name}: stderr lacks {expected:?}: {err}"));
        } else if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
            failures.push(format!("{name}: panic: {err}"));
        } else if out.exists() {
            failures.push(format!("{name}: left an output directory"));
        } else if err
            .lines()
            .any(|l| !(l.starts_with("error") || l.starts_with("warning")))
        {
            failures.push(format!(
                "{name}: a line that is neither an error nor a warning: {err}"
            ));
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(
        failures.is_empty(),
        "{} of {} failed:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}
