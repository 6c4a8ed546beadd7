//! `springwing muscle`: one muscle-lever recording (an Aurora DMC .ddf)
//! analysed as a twitch, a tetanus or a work loop.
use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;
use springwing::muscle::{MuscleOptions, analyse, format, parse_cycles};
use springwing_metrics::muscle::work_loop::WorkLoopOptions;

pub fn muscle(
    file: &Path,
    rising: &[f64],
    relaxing: &[f64],
    gear_ratio: f64,
    cycle_def: &str,
    cycles: &str,
    json: bool,
) -> Result<ExitCode> {
    let opts = MuscleOptions {
        rising: rising.to_vec(),
        relaxing: relaxing.to_vec(),
        work_loop: WorkLoopOptions {
            gear_ratio,
            cycle_def: cycle_def.parse().map_err(anyhow::Error::msg)?,
            keep_cycles: parse_cycles(cycles)?,
            ..Default::default()
        },
    };
    let report = analyse(file, &opts)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", format(&report));
    }
    Ok(ExitCode::SUCCESS)
}
