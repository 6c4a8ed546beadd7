//! `springwing run` (with `--dry-run`: what would run, and why) and
//! `springwing bundle` (run everything, then write the supplementary
//! material).
use std::process::ExitCode;

use anyhow::Result;
use springwing::engine::{Project, RunOptions, Standing};

use super::{Cli, default_jobs, plain_run, targets_or_all};

pub fn run(
    cli: &Cli,
    project: &Project,
    targets: &[String],
    jobs: Option<usize>,
    force: &[String],
    verify: bool,
    dry_run: bool,
) -> Result<ExitCode> {
    let targets = targets_or_all(project, targets);
    if dry_run || cli.verbose {
        // the stale stages, each with its reasons
        let standings = project.status(&targets)?;
        let mut would = 0;
        for (name, standing) in &standings {
            match standing {
                Standing::Stale { reasons } => {
                    would += 1;
                    let why: Vec<String> = reasons.iter().map(|r| r.to_string()).collect();
                    println!("would run  {name:<28} {}", why.join("; "));
                }
                Standing::Fresh { .. } if force.contains(name) => {
                    would += 1;
                    println!("would run  {name:<28} forced");
                }
                Standing::Fresh { key } if cli.verbose => {
                    println!("cached     {name:<28} {}", &key[..12])
                }
                Standing::Fresh { .. } => {}
            }
        }
        println!("{would} of {} stages would run", standings.len());
        if dry_run {
            return Ok(ExitCode::SUCCESS);
        }
    }
    project.run(
        &targets,
        &RunOptions {
            jobs: default_jobs(jobs),
            shared: false,
            force: force.to_vec(),
            verify,
            quiet: cli.quiet,
        },
    )?;
    Ok(ExitCode::SUCCESS)
}

pub fn bundle(cli: &Cli, project: &Project, jobs: Option<usize>) -> Result<ExitCode> {
    let outcomes = project.run(&project.all_names(), &plain_run(jobs, cli.quiet))?;
    springwing::bundle::bundle(project, &outcomes)?;
    Ok(ExitCode::SUCCESS)
}
