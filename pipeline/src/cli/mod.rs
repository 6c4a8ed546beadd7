//! The `springwing` command line: its arguments ([`Cli`], [`Command`]) and
//! [`dispatch`], which hands each subcommand to its own module. Tools that
//! need no project (asr, muscle, simulate, completions) run before one is
//! looked for; study and ensemble open their own projects per point or seed.
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand, ValueEnum};
use springwing::engine::{Project, RunOptions};
use springwing::project;

mod asr;
mod clean;
mod dag;
mod diff;
mod ensemble;
mod lab;
mod muscle;
mod params;
mod run;
mod simulate;
mod status;
mod study;

#[derive(Parser)]
#[command(
    name = "springwing",
    version,
    about = "Regenerate the figures and tables of Springs and Wings (Lynch, 2023)"
)]
pub struct Cli {
    /// Project root (default: the nearest directory with pipeline.toml).
    #[arg(long, global = true)]
    pub root: Option<PathBuf>,
    /// Configuration file (default: <root>/pipeline.toml).
    #[arg(long, global = true)]
    pub config: Option<PathBuf>,
    /// Parameter profile: `full` (paper resolution) or `quick` (small grids).
    #[arg(long, global = true)]
    pub profile: Option<String>,
    /// Print less: no per-stage summary after a run.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// Print more: each stage's key and why it reran.
    #[arg(long, short, global = true, conflicts_with = "quiet")]
    pub verbose: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Run stages (default: everything the report needs), reusing cached results.
    #[command(
        after_help = "Examples:\n  springwing run                 # the whole report\n  springwing run fig1_7 -j 1     # one figure and what it needs\n  springwing run --dry-run       # what would run, and why"
    )]
    Run {
        targets: Vec<String>,
        /// Parallel stages (default: number of cores).
        #[arg(long, short)]
        jobs: Option<usize>,
        /// Recompute these stages even if cached.
        #[arg(long)]
        force: Vec<String>,
        /// Re-hash every cached file instead of trusting unchanged size and mtime.
        #[arg(long)]
        verify: bool,
        /// Say what would run and why, and run nothing.
        #[arg(long)]
        dry_run: bool,
    },
    /// Run the pipeline for several seeds and summarise every seeded metric
    /// and finding over them (reports/out/ensemble/ensemble.csv).
    #[command(
        after_help = "Examples:\n  springwing ensemble --seeds 20 --profile quick\n  springwing ensemble --seeds 5 --first-seed 100 fig1_3"
    )]
    Ensemble {
        /// Stages to run per seed (default: everything).
        targets: Vec<String>,
        /// How many seeds: the first, then the next ones in order.
        #[arg(long)]
        seeds: usize,
        /// The first seed (default: the seed of pipeline.toml).
        #[arg(long)]
        first_seed: Option<u64>,
        #[arg(long, short)]
        jobs: Option<usize>,
        /// Where the members run: here, one after the other, or as one SLURM
        /// array job over the shared project and cache ([executor.slurm] in
        /// pipeline.toml sets partition, time, mem and cpus_per_task).
        #[arg(long, value_enum, default_value_t = ExecutorChoice::Local)]
        executor: ExecutorChoice,
        /// SLURM tasks at once (default: `[executor.slurm] max_tasks`, else no limit).
        #[arg(long)]
        max_tasks: Option<u32>,
        /// Run only the member(s), no summary (what each SLURM task does).
        #[arg(long, hide = true)]
        member: bool,
    },
    /// A parameter study: run at every combination of the values given and
    /// list the metrics that change (reports/out/study/study.csv).
    #[command(
        after_help = "Examples:\n  springwing study --set fig3_6.frequencies=60,120 fig3_6\n  springwing study --set ch2_crossflow.crossflow_fit_periods=5,10 --set ch2_crossflow.cutoff_hz=5,10"
    )]
    Study {
        /// Stages to run at each point (default: everything).
        targets: Vec<String>,
        /// `SECTION.KEY=v1,v2,…` (a section of pipeline.toml); repeat for a grid.
        #[arg(long = "set", required = true)]
        sets: Vec<String>,
        #[arg(long, short)]
        jobs: Option<usize>,
    },
    /// Run everything, then write the supplementary material (folder and zip).
    Bundle {
        #[arg(long, short)]
        jobs: Option<usize>,
    },
    /// Whether each stage is fresh or stale, and why.
    #[command(
        after_help = "Examples:\n  springwing status\n  springwing status --check || echo 'something is stale'\n  springwing status --json fig1_7"
    )]
    Status {
        targets: Vec<String>,
        /// Also print where each fresh stage's outputs are (e.g. ingest's tables).
        #[arg(long)]
        paths: bool,
        /// One JSON object per stage: name, fresh, key, reasons.
        #[arg(long)]
        json: bool,
        /// Exit with status 1 when any stage is stale (for CI).
        #[arg(long)]
        check: bool,
    },
    /// The stage graph.
    #[command(
        after_help = "Examples:\n  springwing dag --format dot | dot -Tsvg > dag.svg\n  springwing dag --format mermaid"
    )]
    Dag {
        #[arg(long, value_enum, default_value_t = DagFormat::Text)]
        format: DagFormat,
    },
    /// Effective parameters of every stage (defaults, pipeline.toml, profile).
    Params { stages: Vec<String> },
    /// Compare two runs: changed stages, metrics and figures.
    Diff {
        /// A run output directory or a git revision.
        base: String,
        /// Default: this project's output directory.
        head: Option<String>,
        /// Exit non-zero when a metric changes by more than the `[diff]` tolerances of this file.
        #[arg(long)]
        fail_on: Option<PathBuf>,
        /// Also write the diff as a short PDF.
        #[arg(long)]
        pdf: Option<PathBuf>,
        /// Fail instead of building a git revision whose source differs from this binary's.
        #[arg(long)]
        no_build: bool,
    },
    /// Run the virtual lab and write its logs to data/raw/ (or --out).
    Lab {
        #[arg(long, default_value = "data/raw")]
        out: PathBuf,
    },
    /// Convert a lab's own logs (text/CSV, or Aurora DMC `.ddf` recordings)
    /// to springwing's MCAP layout.
    Import {
        /// Mapping of columns (or `.ddf` channels) to topics and units (see data/README.md).
        #[arg(long)]
        map: PathBuf,
        files: Vec<PathBuf>,
        #[arg(long, default_value = "data/raw/imported")]
        out: PathBuf,
    },
    /// Remove the cache, the published outputs and `diff`'s revision checkouts.
    Clean,
    /// Shell completions: `springwing completions bash > /etc/bash_completion.d/springwing`.
    Completions { shell: clap_complete::Shell },
    /// Run one simulation of any model outside the report (thesis defaults).
    Simulate {
        /// Model name; `--list` shows them with their parameters.
        model: Option<String>,
        /// Override a parameter: `key=value`.
        #[arg(long = "set")]
        sets: Vec<String>,
        /// Print the result as JSON.
        #[arg(long)]
        json: bool,
        /// Write the time series to this Parquet file.
        #[arg(long)]
        trajectory: Option<PathBuf>,
        /// List the models and their parameters.
        #[arg(long)]
        list: bool,
    },
    /// Analyse one muscle-lever recording (an Aurora DMC .ddf): a twitch or
    /// tetanus timed as workloopR's isometric_timing does, a work loop's
    /// cycles with their work and power as its analyze_workloop does.
    #[command(
        after_help = "Examples:\n  springwing muscle data/recordings/aurora/twitch.ddf\n  springwing muscle tetanus.ddf --rising 25,50,75 --json\n  springwing muscle data/recordings/aurora/workloop.ddf --gear-ratio 2\n  springwing muscle data/recordings/aurora/workloop.ddf --gear-ratio 2 --cycle-def p2p --cycles 3:5 --json"
    )]
    Muscle {
        file: PathBuf,
        /// Rising set points, percent of the rise from stimulus to peak.
        #[arg(long, value_delimiter = ',', default_values_t = [10.0, 90.0])]
        rising: Vec<f64>,
        /// Relaxing set points (a tetanus takes none).
        #[arg(long, value_delimiter = ',', default_values_t = [90.0, 50.0])]
        relaxing: Vec<f64>,
        /// A work loop's lever gear ratio (length / GR, force × GR; workloopR's `fix_GR`).
        #[arg(long, default_value_t = 1.0)]
        gear_ratio: f64,
        /// Where a work loop's cycles start and end, as workloopR's
        /// `cycle_def`: lo (L0 to L0), p2p (peak to peak), t2t (trough to trough).
        #[arg(long, default_value = "lo", value_parser = ["lo", "p2p", "t2t"])]
        cycle_def: String,
        /// A work loop's cycles to analyse, numbered from 1: a range `A:B`
        /// (inclusive, as R's `4:6`) or a list `4,6`.
        #[arg(long, default_value = "4:6")]
        cycles: String,
        #[arg(long)]
        json: bool,
    },
    /// Ancestral-state reconstruction on any Newick tree and tip-state table.
    Asr {
        tree: PathBuf,
        states: PathBuf,
        #[arg(long, value_enum, default_value_t = AsrModel::ER)]
        model: AsrModel,
        /// Fix a node's state: `TIP1,TIP2=STATE` (their MRCA) or `NODE=STATE` (ape number).
        #[arg(long)]
        fix: Vec<String>,
        #[arg(long, value_enum, default_value_t = AsrRootPrior::Equal)]
        root_prior: AsrRootPrior,
        #[arg(long)]
        json: bool,
        /// Print the tree with each node's posterior as annotated NEXUS
        /// (for FigTree, treeio/ggtree or ape's read.nexus).
        #[arg(long, conflicts_with = "json")]
        nexus: bool,
    },
}

#[derive(Clone, Copy, ValueEnum)]
pub enum DagFormat {
    Text,
    Dot,
    Mermaid,
}

/// The Mk models of `asr`.
#[derive(Clone, Copy, ValueEnum)]
#[allow(clippy::upper_case_acronyms)]
pub enum AsrModel {
    /// Equal rates: one rate for every transition.
    #[value(name = "ER")]
    ER,
    /// Symmetric rates.
    #[value(name = "SYM")]
    SYM,
    /// All rates different.
    #[value(name = "ARD")]
    ARD,
}

/// The executors of `ensemble`.
#[derive(Clone, Copy, ValueEnum)]
pub enum ExecutorChoice {
    /// The members one after the other, in this process.
    Local,
    /// One SLURM array task per member (`sbatch --array --wait`).
    Slurm,
}

/// The root priors of `asr`.
#[derive(Clone, Copy, ValueEnum)]
pub enum AsrRootPrior {
    /// 1/k for each state (phytools' fitMk default).
    Equal,
    /// FitzJohn et al. (2009): the root's conditional likelihoods.
    Fitzjohn,
}

/// Runs the parsed command line.
pub fn dispatch(cli: &Cli) -> Result<ExitCode> {
    match &cli.command {
        Command::Asr {
            tree,
            states,
            model,
            fix,
            root_prior,
            json,
            nexus,
        } => asr::asr(tree, states, *model, fix, *root_prior, *json, *nexus),
        Command::Muscle {
            file,
            rising,
            relaxing,
            gear_ratio,
            cycle_def,
            cycles,
            json,
        } => muscle::muscle(
            file,
            rising,
            relaxing,
            *gear_ratio,
            cycle_def,
            cycles,
            *json,
        ),
        Command::Completions { shell } => {
            use clap::CommandFactory;
            clap_complete::generate(
                *shell,
                &mut Cli::command(),
                "springwing",
                &mut std::io::stdout(),
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Simulate {
            model,
            sets,
            json,
            trajectory,
            list,
        } => simulate::simulate(model.as_deref(), sets, *json, trajectory.as_deref(), *list),
        _ => project_command(cli),
    }
}

/// The commands that work on a project (its root from `--root` or the
/// working directory).
fn project_command(cli: &Cli) -> Result<ExitCode> {
    match &cli.command {
        Command::Study {
            targets,
            sets,
            jobs,
        } => study::study(cli, &root(cli)?, targets, sets, *jobs),
        Command::Ensemble {
            targets,
            seeds,
            first_seed,
            jobs,
            executor,
            max_tasks,
            member,
        } => ensemble::ensemble(
            cli,
            &root(cli)?,
            ensemble::Members {
                targets,
                seeds: *seeds,
                first_seed: *first_seed,
                executor: *executor,
                max_tasks: *max_tasks,
                member: *member,
            },
            *jobs,
        ),
        Command::Run {
            targets,
            jobs,
            force,
            verify,
            dry_run,
        } => {
            let (_, project) = open(cli)?;
            run::run(cli, &project, targets, *jobs, force, *verify, *dry_run)
        }
        Command::Bundle { jobs } => run::bundle(cli, &open(cli)?.1, *jobs),
        Command::Status {
            targets,
            paths,
            json,
            check,
        } => status::status(&open(cli)?.1, targets, *paths, *json, *check),
        Command::Dag { format } => dag::dag(&open(cli)?.1, *format),
        Command::Params { stages } => params::params(&open(cli)?.1, stages),
        Command::Diff {
            base,
            head,
            fail_on,
            pdf,
            no_build,
        } => {
            let (root, project) = open(cli)?;
            diff::diff(
                &root,
                &project,
                base,
                head.as_deref(),
                fail_on.as_ref(),
                pdf.as_ref(),
                *no_build,
            )
        }
        Command::Lab { out } => {
            let (root, project) = open(cli)?;
            lab::lab(&root, &project, out)
        }
        Command::Import { map, files, out } => {
            // the project is opened (its configuration checked) as for every
            // command that writes into it
            let (root, _) = open(cli)?;
            lab::import(&root, map, files, out)
        }
        Command::Clean => {
            let (root, project) = open(cli)?;
            clean::clean(&root, &project)
        }
        Command::Asr { .. }
        | Command::Muscle { .. }
        | Command::Completions { .. }
        | Command::Simulate { .. } => unreachable!("run by `dispatch` without a project"),
    }
}

/// The project root: `--root`, else the nearest directory with pipeline.toml.
fn root(cli: &Cli) -> Result<PathBuf> {
    match &cli.root {
        Some(r) => Ok(r.clone()),
        None => project::find_root(&std::env::current_dir()?),
    }
}

/// The project of `--root`, `--config` and `--profile`, with its root.
fn open(cli: &Cli) -> Result<(PathBuf, Project)> {
    let root = root(cli)?;
    let project = project::open(&root, cli.config.as_deref(), cli.profile.as_deref())?;
    Ok((root, project))
}

/// `targets`, or every stage when none is named.
fn targets_or_all(project: &Project, targets: &[String]) -> Vec<String> {
    if targets.is_empty() {
        project.all_names()
    } else {
        targets.to_vec()
    }
}

/// `-j` (default: the number of cores).
fn default_jobs(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()))
}

/// Options of a run that takes the store alone and forces nothing.
fn plain_run(jobs: Option<usize>, quiet: bool) -> RunOptions {
    RunOptions {
        jobs: default_jobs(jobs),
        shared: false,
        force: vec![],
        verify: false,
        quiet,
    }
}
