//! The artifact store: one entry per cache key, published atomically.
//!
//! ```text
//! <cache>/entries/<key>/outputs/...   the stage's outputs
//! <cache>/entries/<key>/entry.json    digests of every output file
//! <cache>/tmp/<key>.<pid>/            a stage's work in progress
//! <cache>/state/<stage>.json          the key components of the stage's last run
//! <cache>/lock                        held by the run that owns the store
//!                                     (shared by the members of an ensemble)
//! <cache>/locks/<key>                 held while one run computes that entry
//! ```
//! A stage writes into `tmp/`; only a complete entry is renamed into
//! `entries/`, so an interrupted run leaves nothing half-written behind.

use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io::{self, Read};
use std::path::{Path, PathBuf};
use std::time::UNIX_EPOCH;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

/// Digest and fingerprint of one output file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct FileRecord {
    pub digest: String,
    pub size: u64,
    /// Modification time (ns) when published: a cheap first check before re-hashing.
    pub mtime_ns: u128,
}

/// A published entry: what each output is.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Entry {
    pub stage: String,
    pub key: String,
    /// Output name -> digest (for a directory: digest over its files).
    pub outputs: BTreeMap<String, String>,
    /// Relative file path -> record, for every file below `outputs/`.
    pub files: BTreeMap<String, FileRecord>,
    pub seconds: f64,
}

/// What a check of an entry found.
#[derive(Debug, PartialEq)]
pub enum Check {
    Missing,
    Valid,
    Corrupt(String),
}

pub struct Store {
    root: PathBuf,
}

impl Store {
    pub fn open(root: &Path) -> Result<Self> {
        for sub in ["entries", "tmp", "state"] {
            fs::create_dir_all(root.join(sub))
                .with_context(|| format!("creating store at {}", root.display()))?;
        }
        Ok(Store {
            root: root.to_path_buf(),
        })
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Takes the store's lock; if another run holds it, says so and waits
    /// (or fails when `wait` is false).
    pub fn lock(&self, wait: bool) -> Result<File> {
        let path = self.root.join("lock");
        let file = File::options()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&path)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                let holder = fs::read_to_string(self.root.join("lock.pid")).unwrap_or_default();
                let holder = holder.trim();
                if !wait {
                    bail!(
                        "another springwing run (pid {holder}) is using the store {}; try again when it finishes",
                        self.root.display()
                    );
                }
                eprintln!(
                    "waiting for another springwing run (pid {holder}) to release {}",
                    self.root.display()
                );
                file.lock()?;
            }
            Err(fs::TryLockError::Error(e)) => return Err(e.into()),
        }
        fs::write(self.root.join("lock.pid"), std::process::id().to_string())?;
        // With the lock held, any work in progress belongs to a dead run.
        for stale in fs::read_dir(self.root.join("tmp"))? {
            let p = stale?.path();
            let _ = if p.is_dir() {
                fs::remove_dir_all(&p)
            } else {
                fs::remove_file(&p)
            };
        }
        Ok(file)
    }

    /// Takes the store's lock shared with other ensemble members (on this
    /// machine or, on a shared file system, on others): they run side by
    /// side, an [`Store::entry_lock`] keeps two from computing one entry, and
    /// a run that needs the store to itself (a plain `run`, `clean`) waits.
    pub fn lock_shared(&self) -> Result<File> {
        let file = File::options()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(self.root.join("lock"))?;
        file.lock_shared()?;
        Ok(file)
    }

    /// Held while a stage computes and publishes the entry `key`: a second
    /// run that wants the same entry waits, then finds it published.
    pub fn entry_lock(&self, key: &str) -> Result<File> {
        let dir = self.root.join("locks");
        fs::create_dir_all(&dir)?;
        let file = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(dir.join(key))?;
        file.lock()?;
        Ok(file)
    }

    pub fn entry_dir(&self, key: &str) -> PathBuf {
        self.root.join("entries").join(key)
    }

    pub fn outputs_dir(&self, key: &str) -> PathBuf {
        self.entry_dir(key).join("outputs")
    }

    pub fn load(&self, key: &str) -> Option<Entry> {
        let text = fs::read_to_string(self.entry_dir(key).join("entry.json")).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// Checks an entry's files against their records. Files whose size and
    /// mtime are unchanged are trusted unless `deep`; the rest are re-hashed.
    pub fn check(&self, key: &str, deep: bool) -> Check {
        self.check_files(key, deep, |_| true)
    }

    /// Re-hashes the files of the named outputs of an entry (an output
    /// directory's files included), whatever their size and mtime.
    pub fn check_outputs(&self, key: &str, outputs: &[&str]) -> Check {
        if outputs.is_empty() {
            return Check::Valid;
        }
        self.check_files(key, true, |rel| {
            outputs
                .iter()
                .any(|o| rel == *o || (o.ends_with('/') && rel.starts_with(o)))
        })
    }

    fn check_files(&self, key: &str, deep: bool, wanted: impl Fn(&str) -> bool) -> Check {
        let Some(entry) = self.load(key) else {
            return if self.entry_dir(key).exists() {
                Check::Corrupt("entry.json is missing or unreadable".into())
            } else {
                Check::Missing
            };
        };
        let base = self.outputs_dir(key);
        for (rel, rec) in entry.files.iter().filter(|(rel, _)| wanted(rel)) {
            let path = base.join(rel);
            let Ok(meta) = fs::metadata(&path) else {
                return Check::Corrupt(format!("{rel} is missing"));
            };
            if !deep && meta.len() == rec.size && mtime_ns(&meta) == rec.mtime_ns {
                continue;
            }
            match hash_file(&path) {
                Ok(d) if d == rec.digest => {}
                Ok(d) => {
                    return Check::Corrupt(format!(
                        "{rel}: digest {} does not match the recorded {}",
                        &d[..12],
                        &rec.digest[..12]
                    ));
                }
                Err(e) => return Check::Corrupt(format!("{rel}: {e}")),
            }
        }
        Check::Valid
    }

    /// Removes an entry (a corrupt one, before recomputing it).
    pub fn evict(&self, key: &str) -> Result<()> {
        let dir = self.entry_dir(key);
        if dir.exists() {
            // Move aside first so a crash mid-removal cannot leave a half entry in place.
            let aside = self
                .root
                .join("tmp")
                .join(format!("evict-{key}.{}", std::process::id()));
            fs::rename(&dir, &aside)?;
            fs::remove_dir_all(&aside)?;
        }
        Ok(())
    }

    /// A fresh work directory for a stage run.
    pub fn begin(&self, key: &str) -> Result<PathBuf> {
        let dir = self
            .root
            .join("tmp")
            .join(format!("{key}.{}", std::process::id()));
        if dir.exists() {
            fs::remove_dir_all(&dir)?;
        }
        fs::create_dir_all(dir.join("outputs"))?;
        Ok(dir)
    }

    /// Hashes a finished work directory and publishes it as the entry for `key`.
    pub fn publish(
        &self,
        work: &Path,
        stage: &str,
        key: &str,
        outputs: &[String],
        seconds: f64,
    ) -> Result<Entry> {
        let out = work.join("outputs");
        let mut files = BTreeMap::new();
        let mut digests = BTreeMap::new();
        for name in outputs {
            let path = out.join(name.trim_end_matches('/'));
            if name.ends_with('/') {
                if !path.is_dir() {
                    bail!("stage `{stage}` did not write its output directory `{name}`");
                }
                let mut h = blake3::Hasher::new();
                for rel in walk(&path)? {
                    let full = path.join(&rel);
                    let rec = record(&full)?;
                    h.update(rel.as_bytes());
                    h.update(rec.digest.as_bytes());
                    files.insert(format!("{}{rel}", name), rec);
                }
                digests.insert(name.clone(), h.finalize().to_hex().to_string());
            } else {
                if !path.is_file() {
                    bail!("stage `{stage}` did not write its output `{name}`");
                }
                let rec = record(&path)?;
                digests.insert(name.clone(), rec.digest.clone());
                files.insert(name.clone(), rec);
            }
        }
        let entry = Entry {
            stage: stage.into(),
            key: key.into(),
            outputs: digests,
            files,
            seconds,
        };
        write_atomic(
            &work.join("entry.json"),
            serde_json::to_string_pretty(&entry)?.as_bytes(),
        )?;
        let dest = self.entry_dir(key);
        if dest.exists() {
            self.evict(key)?;
        }
        fs::rename(work, &dest).with_context(|| format!("publishing {}", dest.display()))?;
        Ok(entry)
    }

    /// Removes every entry, work directory and state; the caller holds the
    /// lock, whose file stays.
    pub fn clear(&self) -> Result<()> {
        for e in fs::read_dir(&self.root)? {
            let p = e?.path();
            if p.file_name().is_some_and(|n| n == "lock") {
                continue;
            }
            if p.is_dir() {
                fs::remove_dir_all(&p)?;
            } else {
                fs::remove_file(&p)?;
            }
        }
        Ok(())
    }

    pub fn state_path(&self, stage: &str) -> PathBuf {
        self.root.join("state").join(format!("{stage}.json"))
    }

    /// Every entry key present.
    pub fn keys(&self) -> Result<Vec<String>> {
        let mut v: Vec<String> = fs::read_dir(self.root.join("entries"))?
            .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().to_string()))
            .collect();
        v.sort();
        Ok(v)
    }
}

/// Relative paths (with `/`) of every file below `dir`, sorted.
pub fn walk(dir: &Path) -> Result<Vec<String>> {
    fn go(base: &Path, dir: &Path, out: &mut Vec<String>) -> io::Result<()> {
        for e in fs::read_dir(dir)? {
            let e = e?;
            let p = e.path();
            // a linked folder is not followed (a link to a parent would loop)
            if e.file_type()?.is_dir() {
                go(base, &p, out)?;
            } else if e.file_type()?.is_symlink() && p.is_dir() {
                continue;
            } else {
                out.push(
                    p.strip_prefix(base)
                        .unwrap()
                        .to_string_lossy()
                        .replace('\\', "/"),
                );
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    go(dir, dir, &mut out).with_context(|| format!("listing {}", dir.display()))?;
    out.sort();
    Ok(out)
}

fn mtime_ns(meta: &fs::Metadata) -> u128 {
    meta.modified()
        .ok()
        .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos())
}

fn record(path: &Path) -> Result<FileRecord> {
    let meta = fs::metadata(path)?;
    Ok(FileRecord {
        digest: hash_file(path)?,
        size: meta.len(),
        mtime_ns: mtime_ns(&meta),
    })
}

/// blake3 of a file's bytes, hex.
pub fn hash_file(path: &Path) -> Result<String> {
    let mut h = blake3::Hasher::new();
    let mut f = File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.finalize().to_hex().to_string())
}

/// Writes a file so that readers see either the old content or the new, never a part.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(parent) = path.parent() {
        fs::create_dir_all(parent)
            .with_context(|| format!("creating directory {}", parent.display()))?;
    }
    // unique per write, not only per process: two threads (or two runs in
    // one process) may write the same file at once, and each must rename
    // its own complete copy
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = path.with_extension(format!("tmp.{}.{n}", std::process::id()));
    fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn publish_one(store: &Store, key: &str, text: &str) -> Entry {
        let work = store.begin(key).unwrap();
        fs::write(work.join("outputs/a.txt"), text).unwrap();
        fs::create_dir_all(work.join("outputs/logs")).unwrap();
        fs::write(work.join("outputs/logs/t1.bin"), [1u8, 2, 3]).unwrap();
        store
            .publish(&work, "s", key, &["a.txt".into(), "logs/".into()], 0.0)
            .unwrap()
    }

    #[test]
    fn publish_then_check_then_detect_corruption() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let entry = publish_one(&store, "k1", "hello");
        assert_eq!(
            entry.outputs["a.txt"],
            blake3::hash(b"hello").to_hex().to_string()
        );
        assert_eq!(store.check("k1", false), Check::Valid);
        assert_eq!(store.check("k2", false), Check::Missing);
        fs::write(store.outputs_dir("k1").join("logs/t1.bin"), [9u8, 2, 3]).unwrap();
        assert!(matches!(store.check("k1", false), Check::Corrupt(m) if m.contains("logs/t1.bin")));
        store.evict("k1").unwrap();
        assert_eq!(store.check("k1", false), Check::Missing);
    }

    #[test]
    fn missing_output_fails_publication_and_leaves_no_entry() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let work = store.begin("k").unwrap();
        let err = store
            .publish(&work, "s", "k", &["missing.txt".into()], 0.0)
            .unwrap_err();
        assert!(err.to_string().contains("missing.txt"));
        assert_eq!(store.check("k", false), Check::Missing);
    }

    #[test]
    fn a_second_run_is_refused_while_the_store_is_locked() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let held = store.lock(false).unwrap();
        let err = store.lock(false).unwrap_err().to_string();
        assert!(
            err.contains("another springwing run") && err.contains(&std::process::id().to_string()),
            "{err}"
        );
        drop(held);
        assert!(store.lock(false).is_ok());
    }

    #[test]
    fn lock_clears_stale_work() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let work = store.begin("k").unwrap();
        fs::write(work.join("outputs/partial"), "half").unwrap();
        let _l = store.lock(false).unwrap();
        assert!(!work.exists());
    }
}
