//! Code versions and tool versions, derived from source at build time (see
//! build.rs; what each digest covers is tabled in [`crate::code_digest`]).

include!(concat!(env!("OUT_DIR"), "/code_versions.rs"));

fn entry(file: &str) -> Option<&'static (&'static str, &'static str, &'static str)> {
    let file = file.replace('\\', "/");
    STAGE_FILES
        .iter()
        .find(|(path, _, _)| file.ends_with(path) || path.ends_with(file.as_str()))
}

/// The code version of a stage defined in `file` (as given by `file!()`).
pub fn of_file(file: &str) -> Option<&'static str> {
    entry(file).map(|(_, v, _)| *v)
}

/// Digest of everything outside a stage's own source that shapes its output:
/// the compiler and the locked packages the stage's code can reach.
pub fn toolchain(file: &str) -> String {
    let deps = entry(file).map_or(CARGO_LOCK, |(_, _, d)| *d);
    blake3::hash(format!("{RUSTC}\n{deps}").as_bytes())
        .to_hex()
        .to_string()
}

/// Human-readable tool versions for the manifest.
pub fn tools() -> serde_json::Value {
    let mut map = serde_json::Map::new();
    map.insert("springwing".into(), env!("CARGO_PKG_VERSION").into());
    map.insert("rustc".into(), RUSTC.into());
    map.insert("cargo_lock_blake3".into(), CARGO_LOCK.into());
    for (name, version) in LOCKED {
        map.insert((*name).into(), (*version).into());
    }
    serde_json::Value::Object(map)
}
