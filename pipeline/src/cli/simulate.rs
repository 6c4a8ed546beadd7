//! `springwing simulate`: one simulation of any model outside the report
//! (thesis defaults, `--set` overrides), its summary and trajectory.
use std::process::ExitCode;

use anyhow::Result;

pub fn simulate(
    model: Option<&str>,
    sets: &[String],
    json: bool,
    trajectory: Option<&std::path::Path>,
    list: bool,
) -> Result<ExitCode> {
    use springwing_simulation::single;
    if list || model.is_none() {
        for m in single::models() {
            println!("{}: {}", m.name, m.description);
            for p in m.parameters {
                println!(
                    "    {:<20} = {:<14} {:<10} {}",
                    p.name,
                    p.default.to_string(),
                    p.unit,
                    p.doc
                );
            }
        }
        return Ok(ExitCode::SUCCESS);
    }
    let pairs = sets
        .iter()
        .map(|s| single::parse_set(s).map_err(anyhow::Error::msg))
        .collect::<Result<Vec<_>>>()?;
    let run = single::simulate(model.unwrap(), &pairs, trajectory.is_some())?;
    if let (Some(path), Some(traj)) = (trajectory, &run.trajectory) {
        let cols = traj
            .columns
            .iter()
            .map(|(n, v)| springwing::table::Col::f64(n.clone(), v.clone()))
            .collect();
        springwing::table::write(path, cols)?;
    }
    let summary = serde_json::json!({"model": run.model, "parameters": run.parameters, "summary": run.summary});
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{}",
            toml::to_string(&summary).unwrap_or_else(|_| summary.to_string())
        );
    }
    Ok(ExitCode::SUCCESS)
}
