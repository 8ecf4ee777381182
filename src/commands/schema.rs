//! `trackdyn schema`: the JSON Schema of an input file kind, for editors, or the
//! template or parameter reference made from it.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::fail;

/// `schema KIND`: the input file kinds.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum SchemaKind {
    /// A scenario (`trackdyn run`).
    Scenario,
    /// A study (`trackdyn study`).
    Study,
    /// The 3D foundation model (`trackdyn calibrate-foundation`).
    Foundation,
    /// The 2.5D ground model (`trackdyn ground transfer`).
    Ground,
    /// A fit (`trackdyn fit`).
    Fit,
    /// A design question (`trackdyn design`).
    Design,
}

/// `schema --format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SchemaFormat {
    Json,
    Template,
    Markdown,
}

#[derive(clap::Args)]
pub struct SchemaArgs {
    /// The kind of file.
    #[arg(value_enum, default_value_t = SchemaKind::Scenario)]
    pub kind: SchemaKind,
    /// json: the JSON Schema; template: the default file, every key described (as
    /// `init` writes it); markdown: the parameter table of docs/parameters.md.
    #[arg(long, value_enum, default_value_t = SchemaFormat::Json)]
    pub format: SchemaFormat,
    /// Write to this file instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

/// `trackdyn schema`.
pub fn main(a: SchemaArgs) -> ExitCode {
    cmd_schema(a.kind, a.format, a.out.as_deref(), a.force)
}

fn cmd_schema(kind: SchemaKind, format: SchemaFormat, out: Option<&Path>, force: bool) -> ExitCode {
    use crate::fit::{DesignSpec, FitSpec};
    use crate::scenario::study::StudySpec;
    use crate::scenario::{foundation3d, schema, Scenario};
    let root = match kind {
        SchemaKind::Scenario => Scenario::schema(),
        SchemaKind::Study => StudySpec::schema(),
        SchemaKind::Foundation => foundation3d::schema(),
        SchemaKind::Ground => crate::scenario::ground::schema(),
        SchemaKind::Fit => FitSpec::schema(),
        SchemaKind::Design => DesignSpec::schema(),
    };
    let text = match (format, kind) {
        (SchemaFormat::Json, _) => {
            serde_json::to_string_pretty(root).expect("a schema is JSON") + "\n"
        }
        (SchemaFormat::Template, SchemaKind::Scenario) => Scenario::template(),
        (SchemaFormat::Template, SchemaKind::Foundation) => foundation3d::template(),
        (SchemaFormat::Template, SchemaKind::Ground) => crate::scenario::ground::template(),
        (SchemaFormat::Template, SchemaKind::Fit) => FitSpec::template(),
        (SchemaFormat::Template, SchemaKind::Design) => DesignSpec::template(),
        (SchemaFormat::Markdown, SchemaKind::Fit | SchemaKind::Design) => {
            return fail(
                2,
                "--format markdown: only a scenario and the 3D foundation file have parameter tables; `--format template` describes every key",
            )
        }
        (SchemaFormat::Markdown, SchemaKind::Scenario) => {
            schema::reference_table(root, &Scenario::default())
        }
        (SchemaFormat::Markdown, SchemaKind::Foundation) => {
            schema::reference_table(root, &foundation3d::Foundation3dFile::default())
        }
        (SchemaFormat::Markdown, SchemaKind::Ground) => {
            schema::reference_table(root, &crate::scenario::ground::GroundFile::default())
        }
        (_, SchemaKind::Study) => {
            return fail(
                2,
                "--format: a study has no defaults to write; `--format json` gives its schema (studies/paper.toml is an example)",
            )
        }
    };
    let Some(path) = out else {
        print!("{text}");
        return ExitCode::SUCCESS;
    };
    if path.exists() && !force {
        return fail(
            2,
            &format!("{} exists; pass --force to overwrite", path.display()),
        );
    }
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    match crate::output::write_atomic(dir, &name, text.as_bytes()) {
        Ok(()) => {
            println!("wrote {}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => fail(1, &format!("cannot write {}: {e}", path.display())),
    }
}
