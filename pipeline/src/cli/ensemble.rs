//! `springwing ensemble`: the pipeline over several seeds, here or as a
//! SLURM array job, and the summary of every seeded metric and finding.
use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;
use springwing::engine::RunOptions;
use springwing::ensemble::{Ensemble, Executor};
use springwing::project;

use super::{Cli, ExecutorChoice, default_jobs};

/// The members an ensemble runs, and where.
pub struct Members<'a> {
    pub targets: &'a [String],
    pub seeds: usize,
    pub first_seed: Option<u64>,
    pub executor: ExecutorChoice,
    pub max_tasks: Option<u32>,
    /// Run only the members, no summary (what each SLURM task does).
    pub member: bool,
}

pub fn ensemble(cli: &Cli, root: &Path, m: Members, jobs: Option<usize>) -> Result<ExitCode> {
    let config = project::load_config(root, cli.config.as_deref())?;
    let first = m.first_seed.unwrap_or(config.seed);
    let ensemble = Ensemble {
        root,
        config_path: cli.config.as_deref(),
        profile: cli.profile.as_deref(),
        seeds: (0..m.seeds as u64).map(|i| first + i).collect(),
        targets: m.targets.to_vec(),
        max_tasks: m.max_tasks,
    };
    let opts = RunOptions {
        jobs: default_jobs(jobs),
        // members may run side by side (SLURM tasks on a shared cache)
        shared: true,
        force: vec![],
        verify: false,
        quiet: cli.quiet,
    };
    if m.member {
        for &seed in &ensemble.seeds {
            ensemble.run_member(seed, &opts)?;
        }
        return Ok(ExitCode::SUCCESS);
    }
    let executor = match m.executor {
        ExecutorChoice::Local => Executor::Local,
        ExecutorChoice::Slurm => Executor::Slurm,
    };
    let path = ensemble.run(executor, &opts)?;
    println!(
        "ensemble of {} seeds: {}",
        ensemble.seeds.len(),
        path.display()
    );
    Ok(ExitCode::SUCCESS)
}
