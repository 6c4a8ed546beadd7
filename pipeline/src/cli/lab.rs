//! `springwing lab` (run the virtual lab and copy its logs out) and
//! `springwing import` (a lab's own logs into springwing's MCAP layout).
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use springwing::engine::Project;
use springwing::stages::lab::{EXPERIMENTS, stage_name};

use super::plain_run;

pub fn lab(root: &Path, project: &Project, out: &Path) -> Result<ExitCode> {
    let labs: Vec<String> = EXPERIMENTS.iter().map(|e| stage_name(e)).collect();
    let outcomes = project.run(&labs, &plain_run(None, false))?;
    let dest = root.join(out);
    let mut n = 0;
    for o in outcomes.iter().filter(|o| labs.contains(&o.stage)) {
        let logs = project.store.outputs_dir(&o.key).join("logs");
        for rel in springwing::store::walk(&logs)? {
            let target = dest.join(&rel);
            std::fs::create_dir_all(target.parent().unwrap())?;
            // a copy, never a link: editing a written log must not touch the cache
            let _ = std::fs::remove_file(&target);
            std::fs::copy(logs.join(&rel), &target)?;
            n += 1;
        }
    }
    println!("lab: {n} logs in {}", dest.display());
    Ok(ExitCode::SUCCESS)
}

pub fn import(root: &Path, map: &Path, files: &[PathBuf], out: &Path) -> Result<ExitCode> {
    let mapping = springwing_ingest::load_mapping(map)?;
    let written = springwing_ingest::import_logs(&mapping, files, &root.join(out))?;
    println!(
        "import: {} logs in {}; set raw_data = {:?} in pipeline.toml to analyse them",
        written.len(),
        root.join(out).display(),
        out
    );
    Ok(ExitCode::SUCCESS)
}
