//! `springwing params`: each stage's effective parameters (defaults,
//! pipeline.toml, profile overrides) as the TOML section it reads.
use std::process::ExitCode;

use anyhow::Result;
use springwing::engine::Project;

use super::targets_or_all;

pub fn params(project: &Project, stages: &[String]) -> Result<ExitCode> {
    for name in targets_or_all(project, stages) {
        project.stage(&name)?;
        println!("[stages.{name}]  # profile {}", project.profile);
        let value = project.params_of(&name);
        let toml = toml::to_string(value).unwrap_or_else(|_| value.to_string());
        println!("{toml}");
    }
    Ok(ExitCode::SUCCESS)
}
