//! `springwing clean`: remove the cache, the published outputs and `diff`'s
//! revision checkouts.
use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;
use springwing::engine::Project;

pub fn clean(root: &Path, project: &Project) -> Result<ExitCode> {
    for tree in springwing::review::remove_checkouts(root)? {
        println!("removed review checkout {}", tree.display());
    }
    // with the store's lock held, so no run is using what goes
    let _lock = project.store.lock(false)?;
    project.store.clear()?;
    println!("removed the cache in {}", project.store.root().display());
    let out = project.out_dir();
    if out.exists() {
        std::fs::remove_dir_all(&out)?;
        println!("removed {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}
