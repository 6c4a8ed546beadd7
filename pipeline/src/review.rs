//! `springwing diff`: what an analysis change did to every stage, metric and
//! figure, between two runs (output directories holding a manifest.json).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use springwing_figures::compare::{Comparison, PixelDiff, compare_svgs};

/// Tolerances for gating a change in review (`[diff]` of reports/tolerances.toml).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiffTolerances {
    #[serde(default)]
    pub default_abs: f64,
    #[serde(default)]
    pub default_rel: f64,
    /// Per `stage:metric`.
    #[serde(default)]
    pub metric: BTreeMap<String, MetricTolerance>,
}

#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricTolerance {
    #[serde(default)]
    pub abs: f64,
    #[serde(default)]
    pub rel: f64,
}

#[derive(Debug, Serialize)]
pub struct MetricChange {
    pub metric: String,
    pub old: Option<f64>,
    pub new: Option<f64>,
    pub abs: Option<f64>,
    pub rel: Option<f64>,
    pub exceeds: bool,
}

#[derive(Debug, Serialize)]
pub struct StageChange {
    pub stage: String,
    pub what: Vec<String>,
}

#[derive(Debug, Serialize)]
pub struct FigureChange {
    pub stage: String,
    pub data_changed: bool,
    pub image_changed: bool,
    /// The pixel-level comparison of the two renderings, when the image changed.
    pub pixels: Option<PixelDiff>,
    /// Why there is no pixel comparison although the image changed.
    pub pixels_missing: Option<String>,
    /// Base, head and difference images (PNG), for the PDF.
    #[serde(skip)]
    pub images: Option<[Vec<u8>; 3]>,
}

/// Compare the rendered figure of `stage` in both run directories.
fn compare_figure(base: &Path, head: &Path, stage: &str) -> Result<Comparison, String> {
    let read = |dir: &Path| {
        let path = dir.join("figures").join(format!("{stage}.svg"));
        std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))
    };
    compare_svgs(&read(base)?, &read(head)?).map_err(|e| format!("rendering {stage}: {e}"))
}

#[derive(Debug, Serialize)]
pub struct Diff {
    pub base: String,
    pub head: String,
    pub stages: Vec<StageChange>,
    pub metrics: Vec<MetricChange>,
    pub figures: Vec<FigureChange>,
    pub unchanged_metrics: usize,
    pub unchanged_figures: usize,
}

impl Diff {
    pub fn exceeded(&self) -> Vec<&MetricChange> {
        self.metrics.iter().filter(|m| m.exceeds).collect()
    }
}

impl DiffTolerances {
    /// The `[diff]` section of a tolerances file (none: every change passes).
    pub fn load(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let table: toml::Table =
            toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
        match table.get("diff") {
            None => Ok(Self {
                default_abs: f64::INFINITY,
                ..Default::default()
            }),
            Some(v) => v
                .clone()
                .try_into()
                .with_context(|| format!("section [diff] of {}", path.display())),
        }
    }
}

/// Resolves one side of a diff: a run output directory, or a git revision
/// that is checked out and run in its own work tree.
pub fn resolve_side(
    root: &Path,
    side: &str,
    profile: &str,
    build: bool,
) -> Result<std::path::PathBuf> {
    let dir = Path::new(side);
    if dir.join("manifest.json").is_file() {
        return Ok(dir.to_path_buf());
    }
    let git = |args: &[&str], cwd: &Path| -> Result<String> {
        let out = std::process::Command::new("git")
            .args(args)
            .current_dir(cwd)
            .output()?;
        anyhow::ensure!(
            out.status.success(),
            "git {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        );
        Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
    };
    let rev = git(
        &["rev-parse", "--verify", &format!("{side}^{{commit}}")],
        root,
    )
    .with_context(|| {
        format!(
            "`{side}` is neither a run output directory (with manifest.json) nor a git revision"
        )
    })?;
    let tree = root.join(".springwing/review").join(&rev);
    if !tree.join("Cargo.toml").is_file() {
        std::fs::create_dir_all(tree.parent().unwrap())?;
        git(
            &["worktree", "add", "--detach", &tree.to_string_lossy(), &rev],
            root,
        )?;
    }
    // A revision whose source is this binary's is run by this binary; any
    // other is built from its own checkout.
    let mut cmd = if crate::source_tree::digest(&tree)? == crate::code_version::SOURCE_DIGEST {
        eprintln!(
            "running revision {} (same source as this binary) in {}",
            &rev[..12],
            tree.display()
        );
        std::process::Command::new(std::env::current_exe()?)
    } else {
        anyhow::ensure!(
            build,
            "revision {} has other source than this binary, and --no-build was given",
            &rev[..12]
        );
        eprintln!(
            "building and running revision {} in {}",
            &rev[..12],
            tree.display()
        );
        let mut c = std::process::Command::new(std::env::var("CARGO").unwrap_or("cargo".into()));
        c.args(["run", "--quiet", "--bin", "springwing", "--manifest-path"])
            .arg(tree.join("Cargo.toml"))
            .arg("--");
        c
    };
    let status = cmd
        .arg("--root")
        .arg(&tree)
        .args(["run", "--quiet", "--profile", profile])
        .status()?;
    anyhow::ensure!(status.success(), "running revision {rev} failed");
    Ok(tree.join("reports/out"))
}

/// Removes the checkouts [`resolve_side`] made under `.springwing/review/`
/// (and git's record of them); returns the directories removed.
pub fn remove_checkouts(root: &Path) -> Result<Vec<std::path::PathBuf>> {
    let dir = root.join(".springwing/review");
    let mut removed = Vec::new();
    for tree in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
        let tree = tree.path();
        let ok = std::process::Command::new("git")
            .args(["worktree", "remove", "--force"])
            .arg(&tree)
            .current_dir(root)
            .status()
            .is_ok_and(|s| s.success());
        if !ok && tree.exists() {
            std::fs::remove_dir_all(&tree)?;
        }
        removed.push(tree);
    }
    if dir.exists() {
        std::fs::remove_dir_all(&dir)?;
        let _ = std::process::Command::new("git")
            .args(["worktree", "prune"])
            .current_dir(root)
            .status();
    }
    Ok(removed)
}

fn load(dir: &Path) -> Result<serde_json::Value> {
    let path = dir.join("manifest.json");
    let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_slice(&bytes).with_context(|| format!("parsing {}", path.display()))
}

fn by_stage(manifest: &serde_json::Value) -> BTreeMap<String, serde_json::Value> {
    manifest["stages"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|s| Some((s["stage"].as_str()?.to_string(), s.clone())))
        .collect()
}

/// Compares two run output directories.
pub fn diff(base: &Path, head: &Path, tol: &DiffTolerances) -> Result<Diff> {
    let (a, b) = (by_stage(&load(base)?), by_stage(&load(head)?));
    let names: BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    let mut d = Diff {
        base: base.display().to_string(),
        head: head.display().to_string(),
        stages: Vec::new(),
        metrics: Vec::new(),
        figures: Vec::new(),
        unchanged_metrics: 0,
        unchanged_figures: 0,
    };
    let null = serde_json::Value::Null;
    for name in names {
        let (x, y) = (a.get(name).unwrap_or(&null), b.get(name).unwrap_or(&null));
        let what = stage_changes(x, y);
        if !what.is_empty() {
            d.stages.push(StageChange {
                stage: name.clone(),
                what,
            });
        }
        metric_changes(name, &x["metrics"], &y["metrics"], tol, &mut d);
        figure_change(base, head, name, &x["outputs"], &y["outputs"], &mut d);
    }
    Ok(d)
}

/// The keys of two JSON objects together, in order.
fn union_keys<'a>(a: &'a serde_json::Value, b: &'a serde_json::Value) -> BTreeSet<&'a String> {
    a.as_object()
        .into_iter()
        .flatten()
        .map(|(k, _)| k)
        .chain(b.as_object().into_iter().flatten().map(|(k, _)| k))
        .collect()
}

/// What differs in a stage's manifest entry between two runs (`x` base,
/// `y` head; null where the run has no such stage): its presence, code,
/// each changed parameter and the seed.
fn stage_changes(x: &serde_json::Value, y: &serde_json::Value) -> Vec<String> {
    let null = serde_json::Value::Null;
    let mut what = Vec::new();
    if x.is_null() {
        what.push("new stage".to_string());
    } else if y.is_null() {
        what.push("stage removed".to_string());
    } else {
        if x["code_version"] != y["code_version"] {
            what.push("code changed".into());
        }
        if x["parameters"] != y["parameters"] {
            let (pa, pb) = (&x["parameters"], &y["parameters"]);
            for k in union_keys(pa, pb) {
                if pa.get(k) != pb.get(k) {
                    what.push(format!(
                        "parameter {k}: {} → {}",
                        pa.get(k).unwrap_or(&null),
                        pb.get(k).unwrap_or(&null)
                    ));
                }
            }
        }
        if x["seed"] != y["seed"] {
            what.push(format!("seed: {} → {}", x["seed"], y["seed"]));
        }
    }
    what
}

/// Each metric of stage `name` that changed (`ma` base, `mb` head), and
/// whether it moved beyond its tolerance; unchanged ones are counted.
fn metric_changes(
    name: &str,
    ma: &serde_json::Value,
    mb: &serde_json::Value,
    tol: &DiffTolerances,
    d: &mut Diff,
) {
    for k in union_keys(ma, mb) {
        let (old, new) = (
            ma.get(k).and_then(|v| v.as_f64()),
            mb.get(k).and_then(|v| v.as_f64()),
        );
        if old == new && ma.get(k) == mb.get(k) {
            d.unchanged_metrics += 1;
            continue;
        }
        let id = format!("{name}:{k}");
        let (abs, rel) = match (old, new) {
            (Some(o), Some(n)) => (Some(n - o), (o != 0.0).then(|| (n - o) / o.abs())),
            _ => (None, None),
        };
        let t = tol.metric.get(&id).copied().unwrap_or(MetricTolerance {
            abs: tol.default_abs,
            rel: tol.default_rel,
        });
        let exceeds = match (old, new) {
            (Some(o), Some(n)) => (n - o).abs() > t.abs.max(t.rel * o.abs()),
            _ => true,
        };
        d.metrics.push(MetricChange {
            metric: id,
            old,
            new,
            abs,
            rel,
            exceeds,
        });
    }
}

/// Whether stage `name`'s figure changed (its data or its image; `fa` base,
/// `fb` head outputs), with the pixel comparison of a changed image;
/// unchanged figures are counted.
fn figure_change(
    base: &Path,
    head: &Path,
    name: &str,
    fa: &serde_json::Value,
    fb: &serde_json::Value,
    d: &mut Diff,
) {
    if fa.get("figure.svg").is_none() && fb.get("figure.svg").is_none() {
        return;
    }
    let data_changed = fa.get("data.parquet") != fb.get("data.parquet");
    let image_changed = fa.get("figure.svg") != fb.get("figure.svg");
    if !(data_changed || image_changed) {
        d.unchanged_figures += 1;
        return;
    }
    let compared = image_changed.then(|| compare_figure(base, head, name));
    let (pixels, pixels_missing, images) = match compared {
        Some(Ok(c)) => (
            Some(c.diff),
            None,
            Some([c.base_png, c.head_png, c.diff_png]),
        ),
        Some(Err(why)) => (None, Some(why), None),
        None => (None, None, None),
    };
    d.figures.push(FigureChange {
        stage: name.to_string(),
        data_changed,
        image_changed,
        pixels,
        pixels_missing,
        images,
    });
}

fn num(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{v:.6}"))
}

/// The diff as Markdown, for a pull-request comment.
pub fn markdown(d: &Diff) -> String {
    let mut s = format!("# springwing diff\n\n`{}` → `{}`\n\n", d.base, d.head);
    s.push_str(&format!(
        "## Stages whose code or parameters changed ({})\n\n",
        d.stages.len()
    ));
    if !d.stages.is_empty() {
        s.push_str("| stage | change |\n|---|---|\n");
        for c in &d.stages {
            s.push_str(&format!("| `{}` | {} |\n", c.stage, c.what.join("; ")));
        }
        s.push('\n');
    }
    s.push_str(&format!(
        "## Metrics that changed ({}; {} unchanged)\n\n",
        d.metrics.len(),
        d.unchanged_metrics
    ));
    if !d.metrics.is_empty() {
        s.push_str("| metric | old | new | change | relative | beyond tolerance |\n|---|---:|---:|---:|---:|---|\n");
        for m in &d.metrics {
            let rel = m.rel.map_or("—".into(), |r| format!("{:+.3} %", 100.0 * r));
            s.push_str(&format!(
                "| `{}` | {} | {} | {} | {rel} | {} |\n",
                m.metric,
                num(m.old),
                num(m.new),
                num(m.abs),
                if m.exceeds { "**yes**" } else { "no" }
            ));
        }
        s.push('\n');
    }
    s.push_str(&format!(
        "## Figures that changed ({}; {} unchanged)\n\n",
        d.figures.len(),
        d.unchanged_figures
    ));
    if !d.figures.is_empty() {
        s.push_str("| figure stage | data | image | pixels changed |\n|---|---|---|---:|\n");
        for f in &d.figures {
            let yn = |b: bool| if b { "changed" } else { "same" };
            s.push_str(&format!(
                "| `{}` | {} | {} | {} |\n",
                f.stage,
                yn(f.data_changed),
                yn(f.image_changed),
                pixel_summary(f)
            ));
        }
    }
    s
}

/// "1.23 % (max Δ 255)", or why the images could not be compared.
fn pixel_summary(f: &FigureChange) -> String {
    match (&f.pixels, &f.pixels_missing) {
        (Some(p), _) => format!(
            "{:.2} % of {}×{} (max Δ {}){}",
            100.0 * p.changed_fraction,
            p.width,
            p.height,
            p.max_delta,
            if p.size_changed { ", size changed" } else { "" }
        ),
        (None, Some(why)) => format!("not compared: {why}"),
        (None, None) => "—".into(),
    }
}

/// The diff as a short PDF, laid out by `reports/diff.typ`.
pub fn pdf(root: &Path, d: &Diff) -> Result<Vec<u8>> {
    let template = root.join("reports/diff.typ");
    let mut files = BTreeMap::new();
    files.insert(
        "diff.typ".to_string(),
        std::fs::read(&template).with_context(|| format!("reading {}", template.display()))?,
    );
    files.insert("diff.json".to_string(), serde_json::to_vec(d)?);
    for f in &d.figures {
        if let Some(images) = &f.images {
            for (side, png) in ["base", "head", "diff"].iter().zip(images) {
                files.insert(format!("figures/{}-{side}.png", f.stage), png.clone());
            }
        }
    }
    let doc = springwing_report::Document {
        main: "diff.typ".into(),
        files,
        date: (2023, 6, 1),
        ident: "springwing-diff".into(),
    };
    Ok(springwing_report::compile_pdf(&doc)?)
}
