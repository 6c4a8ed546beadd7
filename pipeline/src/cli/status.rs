//! `springwing status`: whether each stage is fresh or stale, and why (as
//! text or JSON; `--check` fails when anything is stale).
use std::process::ExitCode;

use anyhow::Result;
use springwing::engine::{Project, Standing};

use super::targets_or_all;

pub fn status(
    project: &Project,
    targets: &[String],
    paths: bool,
    json: bool,
    check: bool,
) -> Result<ExitCode> {
    let standings = project.status(&targets_or_all(project, targets))?;
    let stale = standings
        .iter()
        .filter(|(_, s)| matches!(s, Standing::Stale { .. }))
        .count();
    let verdict = if check && stale > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    };
    if json {
        let rows: Vec<serde_json::Value> = standings
            .iter()
            .map(|(name, s)| match s {
                Standing::Fresh { key } => serde_json::json!({
                    "stage": name, "fresh": true, "key": key,
                    "outputs": project.store.outputs_dir(key),
                }),
                Standing::Stale { reasons } => serde_json::json!({
                    "stage": name, "fresh": false,
                    "reasons": reasons.iter().map(|r| r.to_string()).collect::<Vec<_>>(),
                }),
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(verdict);
    }
    for (name, standing) in standings {
        match standing {
            Standing::Fresh { key } if paths => println!(
                "fresh  {name:<28} {}",
                project.store.outputs_dir(&key).display()
            ),
            Standing::Fresh { key } => println!("fresh  {name:<28} {}", &key[..12]),
            Standing::Stale { reasons } => {
                let why: Vec<String> = reasons.iter().map(|r| r.to_string()).collect();
                println!("stale  {name:<28} {}", why.join("; "));
            }
        }
    }
    println!("profile {}: {stale} stale", project.profile);
    Ok(verdict)
}
