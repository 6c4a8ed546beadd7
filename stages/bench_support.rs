//! What the benchmarks of every science crate measure besides wall time,
//! read from /proc (Linux; NaN elsewhere). Included by each bench with
//! `#[path = "../../bench_support.rs"] mod bench_support;`.
#![allow(dead_code)]

/// CPU seconds this process has used (user + system, all threads): on a
/// machine shared with other work, wall time alone overstates the cost.
pub fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let f: Vec<&str> = s.rsplit_once(')')?.1.split_whitespace().collect();
            Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

/// Peak resident memory (MiB) since the last reset (VmHWM); with `reset`,
/// starts a new peak from the current resident size, so a later peak
/// includes what earlier work left allocated.
pub fn peak_rss_mib(reset: bool) -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kb = s.lines().find_map(|l| {
        l.strip_prefix("VmHWM:")?
            .trim()
            .strip_suffix("kB")?
            .trim()
            .parse::<f64>()
            .ok()
    });
    if reset {
        let _ = std::fs::write("/proc/self/clear_refs", "5");
    }
    kb.map_or(f64::NAN, |kb| kb / 1024.0)
}
