//! Derives every stage's code version from source, at build time.
//!
//! A stage is defined in one file under `src/stages/`. Its code version is a
//! digest of that file, of every pipeline module it reaches through
//! `crate::`/`super::` paths, and of every `springwing_*` science crate it
//! names (with the science crates they depend on). No number to bump by hand:
//! editing any of that source changes the version, so a cached result can
//! never outlive the code that made it. What is digested is the code, not
//! its comments or tests, and only the locked packages the stage can reach:
//! see the table in `src/code_digest.rs`.

use std::fs;
use std::path::PathBuf;

#[path = "src/code_digest.rs"]
mod code_digest;
#[path = "src/source_tree.rs"]
mod source_tree;
#[path = "src/stage_versions.rs"]
mod stage_versions;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let root = manifest.parent().unwrap().to_path_buf();

    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=../stages");
    println!("cargo:rerun-if-changed=../Cargo.lock");
    println!("cargo:rerun-if-changed=../Cargo.toml");
    println!("cargo:rerun-if-changed=Cargo.toml");
    println!("cargo:rerun-if-changed=../tests");

    let lock_text = fs::read_to_string(root.join("Cargo.lock")).unwrap_or_default();
    let mut out = String::new();
    out.push_str(
        "/// (stage definition file, code version, digest of the locked packages it reaches)\npub const STAGE_FILES: &[(&str, &str, &str)] = &[\n",
    );
    for v in stage_versions::stage_versions(&root) {
        out.push_str(&format!(
            "    ({:?}, {:?}, {:?}),\n",
            v.file, v.code, v.deps
        ));
    }
    out.push_str("];\n");

    // Toolchain: the compiler and every locked dependency version.
    let rustc = std::process::Command::new(std::env::var("RUSTC").unwrap_or("rustc".into()))
        .arg("-V")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    let lock = lock_text.as_bytes();
    out.push_str(&format!("pub const RUSTC: &str = {rustc:?};\n"));
    out.push_str(&format!(
        "/// Digest of all the source this binary is built from.\npub const SOURCE_DIGEST: &str = {:?};\n",
        source_tree::digest(&root).unwrap()
    ));
    out.push_str(&format!(
        "pub const CARGO_LOCK: &str = {:?};\n",
        blake3::hash(lock).to_hex().to_string()
    ));
    let versions: Vec<String> = ["typst", "polars", "plotters", "mcap", "rayon", "serde"]
        .iter()
        .filter_map(|p| locked_version(&lock_text, p).map(|v| format!("({p:?}, {v:?})")))
        .collect();
    out.push_str(&format!(
        "pub const LOCKED: &[(&str, &str)] = &[{}];\n",
        versions.join(", ")
    ));

    let dest = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("code_versions.rs");
    fs::write(dest, out).unwrap();
}

fn locked_version(lock: &str, package: &str) -> Option<String> {
    let needle = format!("name = \"{package}\"\nversion = \"");
    let i = lock.find(&needle)? + needle.len();
    Some(lock[i..].split('"').next()?.to_string())
}
