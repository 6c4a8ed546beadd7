//! `springwing study`: run at every combination of the parameter values
//! given and list the metrics that change.
use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;

use super::{Cli, plain_run};

pub fn study(
    cli: &Cli,
    root: &Path,
    targets: &[String],
    sets: &[String],
    jobs: Option<usize>,
) -> Result<ExitCode> {
    let axes = sets
        .iter()
        .map(|s| springwing::study::parse_axis(s))
        .collect::<Result<Vec<_>>>()?;
    let path = springwing::study::run(
        root,
        cli.config.as_deref(),
        cli.profile.as_deref(),
        &axes,
        targets,
        &plain_run(jobs, cli.quiet),
    )?;
    println!(
        "study of {} points: {}",
        springwing::study::grid(&axes).len(),
        path.display()
    );
    Ok(ExitCode::SUCCESS)
}
