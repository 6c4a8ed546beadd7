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

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

#[path = "src/code_digest.rs"]
mod code_digest;
#[path = "src/source_tree.rs"]
mod source_tree;
use code_digest::{Locked, crates_named, lock_closure, parse_lock, rust_tokens};
use source_tree::sorted_dir;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let root = manifest.parent().unwrap().to_path_buf();
    let src = manifest.join("src");

    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=../stages");
    println!("cargo:rerun-if-changed=../Cargo.lock");
    println!("cargo:rerun-if-changed=../Cargo.toml");
    println!("cargo:rerun-if-changed=Cargo.toml");

    // Science crates: digest of their own source and manifest, then folded
    // with the digests of the springwing crates they depend on.
    let lock_text = fs::read_to_string(root.join("Cargo.lock")).unwrap_or_default();
    let lock = parse_lock(&lock_text);
    let mut own = BTreeMap::new();
    let mut deps = BTreeMap::new();
    for entry in sorted_dir(&root.join("stages")) {
        if !entry.join("Cargo.toml").exists() {
            continue;
        }
        let name = entry.file_name().unwrap().to_string_lossy().to_string();
        let mut h = blake3::Hasher::new();
        // what the stages run: not the crate's own tests and benchmarks
        hash_code_tree(&mut h, &entry, &entry, &["tests", "benches", "examples"]);
        own.insert(name.clone(), h.finalize());
        let toml = fs::read_to_string(entry.join("Cargo.toml")).unwrap();
        deps.insert(name, crate_refs(&toml, "springwing-"));
    }
    let mut crates = BTreeMap::new();
    for name in own.keys() {
        let mut seen = BTreeSet::new();
        collect(name, &deps, &mut seen);
        let mut h = blake3::Hasher::new();
        for c in &seen {
            h.update(c.as_bytes());
            h.update(own[c].as_bytes());
        }
        crates.insert(name.clone(), (h.finalize().to_hex().to_string(), seen));
    }

    // Stage definition files and the pipeline modules they reach.
    let mut out = String::new();
    out.push_str(
        "/// (stage definition file, code version, digest of the locked packages it reaches)\npub const STAGE_FILES: &[(&str, &str, &str)] = &[\n",
    );
    // Stages live in src/stages/; the end-to-end tests define small ones in tests/.
    let mut defs = sorted_dir(&src.join("stages"));
    defs.extend(sorted_dir(&root.join("tests")));
    println!("cargo:rerun-if-changed=../tests");
    for file in defs {
        if file.extension().is_none_or(|e| e != "rs") {
            continue;
        }
        let mut modules = BTreeSet::new();
        reach(&file, &src, &mut modules);
        let mut h = blake3::Hasher::new();
        let mut used_crates = BTreeSet::new();
        let mut external = BTreeSet::new();
        for m in &modules {
            let text = code_text(m);
            h.update(m.strip_prefix(&root).unwrap().to_string_lossy().as_bytes());
            h.update(text.as_bytes());
            for c in crate_refs(&text, "springwing_") {
                used_crates.insert(c);
            }
            external.extend(crates_named(&text, &lock));
        }
        // the locked packages the stage can reach: the external crates its
        // code names and everything its science crates depend on
        let mut roots: Vec<String> = external.into_iter().collect();
        for c in &used_crates {
            if let Some((digest, closure)) = crates.get(c) {
                h.update(c.as_bytes());
                h.update(digest.as_bytes());
                roots.extend(closure.iter().map(|c| format!("springwing-{c}")));
            }
        }
        let rel = file
            .strip_prefix(&root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        out.push_str(&format!(
            "    ({rel:?}, {:?}, {:?}),\n",
            h.finalize().to_hex().to_string(),
            dependency_digest(&lock, &roots)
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

/// A source file as the code version sees it: Rust as its tokens (without
/// comments, doc comments or test items), anything else as it is.
fn code_text(path: &Path) -> String {
    let text = fs::read_to_string(path).unwrap();
    if path.extension().is_some_and(|e| e == "rs") {
        rust_tokens(&text).unwrap_or(text)
    } else {
        text
    }
}

/// [`source_tree::hash_tree`] over code as [`code_text`] reads it.
fn hash_code_tree(h: &mut blake3::Hasher, base: &Path, dir: &Path, skip: &[&str]) {
    for p in sorted_dir(dir) {
        let name = p.file_name().unwrap_or_default().to_string_lossy();
        if name.starts_with('.') || name == "target" || (p.is_dir() && skip.contains(&&*name)) {
            continue;
        }
        if p.is_dir() {
            hash_code_tree(h, base, &p, &[]);
        } else {
            let rel = p.strip_prefix(base).unwrap_or(&p);
            h.update(rel.to_string_lossy().replace('\\', "/").as_bytes());
            match fs::read_to_string(&p) {
                Ok(_) => h.update(code_text(&p).as_bytes()),
                Err(_) => h.update(&fs::read(&p).unwrap()),
            };
        }
    }
}

/// Digest of the locked packages reachable from `roots`.
fn dependency_digest(lock: &BTreeMap<String, Vec<Locked>>, roots: &[String]) -> String {
    let mut h = blake3::Hasher::new();
    for line in lock_closure(lock, roots) {
        h.update(line.as_bytes());
        h.update(b"\n");
    }
    h.finalize().to_hex().to_string()
}

/// Names following `prefix` (e.g. `springwing_signal` -> `signal`).
fn crate_refs(text: &str, prefix: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in text.match_indices(prefix) {
        let rest = &text[i + prefix.len()..];
        let name: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.insert(name.replace('_', "-"));
        }
    }
    out
}

fn collect(name: &str, deps: &BTreeMap<String, BTreeSet<String>>, seen: &mut BTreeSet<String>) {
    if !seen.insert(name.to_string()) {
        return;
    }
    for d in deps.get(name).into_iter().flatten() {
        if deps.contains_key(d) {
            collect(d, deps, seen);
        }
    }
}

/// The file itself plus every pipeline module reachable via `crate::m` or `super::m`.
fn reach(file: &Path, src: &Path, seen: &mut BTreeSet<PathBuf>) {
    if !seen.insert(file.to_path_buf()) {
        return;
    }
    let text = code_text(file);
    for (prefix, base) in [
        ("crate::", src.to_path_buf()),
        ("super::", file.parent().unwrap().to_path_buf()),
    ] {
        for (i, _) in text.match_indices(prefix) {
            let name: String = text[i + prefix.len()..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            for candidate in [
                base.join(format!("{name}.rs")),
                base.join(&name).join("mod.rs"),
            ] {
                if candidate.is_file() {
                    reach(&candidate, src, seen);
                }
            }
        }
    }
}

fn locked_version(lock: &str, package: &str) -> Option<String> {
    let needle = format!("name = \"{package}\"\nversion = \"");
    let i = lock.find(&needle)? + needle.len();
    Some(lock[i..].split('"').next()?.to_string())
}
