//! Code versions and tool versions, derived from source at build time (see build.rs).

include!(concat!(env!("OUT_DIR"), "/code_versions.rs"));

/// The code version of a stage defined in `file` (as given by `file!()`).
pub fn of_file(file: &str) -> Option<&'static str> {
    let file = file.replace('\\', "/");
    STAGE_FILES
        .iter()
        .find(|(path, _)| file.ends_with(path) || path.ends_with(file.as_str()))
        .map(|(_, v)| *v)
}

/// Digest of everything outside the stage's own source that shapes its output:
/// the compiler and every locked dependency.
pub fn toolchain() -> String {
    blake3::hash(format!("{RUSTC}\n{CARGO_LOCK}").as_bytes())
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
