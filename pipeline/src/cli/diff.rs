//! `springwing diff`: compare two runs (output directories or git
//! revisions): changed stages, metrics and figures, optionally as a PDF and
//! failing when a metric moves beyond the tolerances.
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use springwing::engine::Project;
use springwing::review;

pub fn diff(
    root: &Path,
    project: &Project,
    base: &str,
    head: Option<&str>,
    fail_on: Option<&PathBuf>,
    pdf: Option<&PathBuf>,
    no_build: bool,
) -> Result<ExitCode> {
    let base_dir = review::resolve_side(root, base, &project.profile, !no_build)?;
    let head_dir = match head {
        Some(h) => review::resolve_side(root, h, &project.profile, !no_build)?,
        None => project.out_dir(),
    };
    // Relative paths are taken from the working directory, else from the project root.
    let near = |p: &PathBuf| if p.exists() { p.clone() } else { root.join(p) };
    let tol = match fail_on {
        Some(f) => review::DiffTolerances::load(&near(f))?,
        None => review::DiffTolerances {
            default_abs: f64::INFINITY,
            ..Default::default()
        },
    };
    let d = review::diff(&base_dir, &head_dir, &tol)?;
    print!("{}", review::markdown(&d));
    if let Some(path) = pdf {
        std::fs::write(path, review::pdf(root, &d)?)?;
    }
    let exceeded = d.exceeded();
    if fail_on.is_some() && !exceeded.is_empty() {
        eprintln!("{} metric change(s) exceed the tolerances", exceeded.len());
        return Ok(ExitCode::from(3));
    }
    Ok(ExitCode::SUCCESS)
}
