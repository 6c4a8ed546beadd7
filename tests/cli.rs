//! The `springwing` command end to end on the real stages (quick profile):
//! the report PDF, caching across runs, an interrupted run, bad configuration.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_springwing");

/// A copy of the project whose store is shared by the tests that run the
/// whole report: the store is content-addressed, so sharing it changes no
/// result, and the quick report is computed once per test binary build.
fn shared_project() -> tempfile::TempDir {
    let dir = project();
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("springwing-shared-cache");
    let cfg = dir.path().join("pipeline.toml");
    let text = fs::read_to_string(&cfg).unwrap();
    fs::write(
        &cfg,
        format!("cache_dir = {:?}\n{text}", cache.display().to_string()),
    )
    .unwrap();
    dir
}

/// A copy of the project's configuration and report templates in a temp dir.
fn project() -> tempfile::TempDir {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf();
    let dir = tempfile::tempdir().unwrap();
    fs::copy(repo.join("pipeline.toml"), dir.path().join("pipeline.toml")).unwrap();
    copy_dir(&repo.join("reports"), &dir.path().join("reports"));
    if repo.join("data").is_dir() {
        copy_dir(&repo.join("data"), &dir.path().join("data"));
    }
    dir
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap();
        if name == "out" || name == "raw" {
            continue;
        }
        if p.is_dir() {
            copy_dir(&p, &to.join(name));
        } else {
            fs::copy(&p, to.join(name)).unwrap();
        }
    }
}

fn springwing(root: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(BIN);
    cmd.arg("--root")
        .arg(root)
        .arg("--profile")
        .arg("quick")
        .args(args);
    cmd.env("SOURCE_DATE_EPOCH", "1685577600");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().unwrap()
}

fn ok(out: &Output) -> String {
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "springwing failed:\n{text}");
    text
}

/// A stage's status in the run's closing summary table.
fn summary_status(output: &str, stage: &str) -> String {
    output
        .lines()
        .find_map(|l| {
            let mut cols = l.split_whitespace();
            (cols.next() == Some(stage)).then(|| cols.next().unwrap_or("").to_string())
        })
        .unwrap_or_default()
}

/// `springwing import --map MAP --out OUT FILE`.
fn import(root: &Path, map: &Path, out: &str, file: &Path) -> Output {
    springwing(
        root,
        &[
            "import",
            "--map",
            map.to_str().unwrap(),
            "--out",
            out,
            file.to_str().unwrap(),
        ],
        &[],
    )
}

fn pdf(root: &Path) -> PathBuf {
    root.join("reports/out/springwing.pdf")
}

fn pdf_text(path: &Path) -> String {
    let out = Command::new("pdftotext")
        .arg(path)
        .arg("-")
        .output()
        .expect(
            "pdftotext (poppler-utils) is needed to read the report's text; .ci/run installs it",
        );
    assert!(out.status.success());
    String::from_utf8_lossy(&out.stdout).to_string()
}

#[test]
fn report_is_a_pdf_with_the_figure_and_a_second_run_is_all_cached() {
    let dir = shared_project();
    ok(&springwing(dir.path(), &["run"], &[]));
    let bytes = fs::read(pdf(dir.path())).unwrap();
    assert!(bytes.starts_with(b"%PDF-") && bytes.trim_ascii_end().ends_with(b"%%EOF"));
    let text = pdf_text(&pdf(dir.path()));
    assert!(text.contains("Figure 1.9b"), "{text}");

    assert!(
        text.contains("Theoretical dynamic efficiency of a parallel spring-wing at resonance"),
        "{text}"
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&fs::read(dir.path().join("reports/out/manifest.json")).unwrap())
            .unwrap();
    assert!(
        manifest["stages"]
            .as_array()
            .unwrap()
            .iter()
            .any(|s| s["stage"] == "report")
    );

    // One page-referenced entry in the list of figures per figure and table of the run.
    let report_key = manifest["stages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["stage"] == "report")
        .unwrap()["key"]
        .as_str()
        .unwrap()
        .to_string();
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join("springwing-shared-cache");
    let data: serde_json::Value = serde_json::from_slice(
        &fs::read(
            cache
                .join("entries")
                .join(&report_key)
                .join("outputs/report.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let figures = data["figures"].as_array().unwrap();
    assert!(figures.len() > 50, "only {} figures", figures.len());
    // every figure and table of the thesis has an entry (data, schematic or
    // a placeholder saying what is missing): 50 figures and 7 tables
    let numbers: Vec<&str> = figures
        .iter()
        .map(|f| f["number"].as_str().unwrap())
        .collect();
    let covers = |thesis: &str| {
        numbers.iter().any(|n| {
            n.strip_prefix(thesis)
                .is_some_and(|rest| !rest.starts_with(|c: char| c.is_ascii_digit()))
        })
    };
    let mut thesis: Vec<String> = Vec::new();
    for (chapter, count) in [
        ("1", 11),
        ("2", 7),
        ("3", 12),
        ("4", 6),
        ("A", 1),
        ("B", 1),
        ("C", 4),
        ("D", 8),
    ] {
        thesis.extend((1..=count).map(|i| format!("Figure {chapter}.{i}")));
    }
    thesis.extend(["2.1", "2.2", "2.3", "3.1", "D.1", "D.2", "D.3"].map(|t| format!("Table {t}")));
    let missing: Vec<&String> = thesis.iter().filter(|t| !covers(t)).collect();
    assert!(missing.is_empty(), "no entry for {missing:?}");
    // List entries read "Figure 1.9b Title . . . page"; captions read "Figure 1.9b. Title".
    let list = text.as_str();
    for f in figures {
        let number = f["number"].as_str().unwrap();
        // pdftotext starts each page with a form feed.
        let lines: Vec<&str> = list
            .lines()
            .map(|l| l.trim_start_matches('\u{c}'))
            .collect();
        let at = lines
            .iter()
            .position(|l| l.starts_with(&format!("{number} ")))
            .unwrap_or_else(|| {
                panic!(
                    "{number} is not in the list of figures: {:?}",
                    lines
                        .iter()
                        .filter(|l| l.contains(number))
                        .take(3)
                        .collect::<Vec<_>>()
                )
            });
        // A long title wraps: the page number ends the entry's first or second line.
        let ends_in_page = |l: &str| {
            l.trim_end()
                .chars()
                .last()
                .is_some_and(|c| c.is_ascii_digit())
        };
        assert!(
            ends_in_page(lines[at]) || lines.get(at + 1).is_some_and(|l| ends_in_page(l)),
            "{number}: no page number in {:?}",
            &lines[at..(at + 2).min(lines.len())]
        );
    }

    // the HTML twin, in a real browser: every figure's image has rendered
    // and the page logs nothing to the console (no error, no warning)
    let html = dir.path().join("reports/out/html/index.html");
    let profile = tempfile::tempdir().unwrap();
    let browser = Command::new("chromium")
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(["--virtual-time-budget=10000", "--dump-dom"])
        .arg(format!("file://{}", html.display()))
        .output()
        .expect("chromium renders the HTML report; tools/prerequisites.sh installs it");
    let dom = String::from_utf8_lossy(&browser.stdout);
    let images = figures.iter().filter(|f| f["kind"] != "table").count();
    assert!(
        dom.contains(&format!(
            "data-images=\"{images}\" data-broken-images=\"0\""
        )),
        "{}",
        dom.lines()
            .find(|l| l.contains("<body"))
            .unwrap_or("no <body>")
    );
    let log = String::from_utf8_lossy(&browser.stderr);
    let console: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(console.is_empty(), "{console:?}");
    for f in figures {
        assert!(
            dom.contains(f["number"].as_str().unwrap()),
            "{} missing from the HTML",
            f["number"]
        );
    }

    // every figure but the drawn schematics prints its text at 7 pt or more,
    // and no caption names a panel its figure lacks
    let report = manifest["stages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["stage"] == "report")
        .unwrap();
    assert_eq!(
        report["metrics"]["figures with text under the minimum size"], 0,
        "{}",
        report["metrics"]
    );
    assert_eq!(
        report["metrics"]["caption warnings"], 0,
        "{}",
        report["metrics"]
    );

    // what a reader sees at once: no NaN printed as a value, no raw markup,
    // no float noise or negative zero, no provenance line without its figure
    let pages: Vec<&str> = text.split('\u{c}').collect();
    let defects = springwing_report::lint::lint_pages(&pages);
    assert!(
        defects.is_empty(),
        "{} defects in the report:\n{}",
        defects.len(),
        defects
            .iter()
            .map(|d| format!("page {}: {}: {}", d.page, d.kind, d.line))
            .collect::<Vec<_>>()
            .join("\n")
    );

    let second = ok(&springwing(dir.path(), &["run"], &[]));
    assert!(second.contains(" 0 ran,"), "{second}");
    let status = ok(&springwing(dir.path(), &["status"], &[]));
    assert!(status.contains(": 0 stale"), "{status}");

    // the other documents' templates are not the report's inputs: editing
    // them reruns nothing; editing the report's own library reruns it
    let reports = dir.path().join("reports");
    for other in ["ensemble.typ", "diff.typ"] {
        let path = reports.join(other);
        let text = fs::read_to_string(&path).unwrap();
        fs::write(&path, format!("{text}\n// edited\n")).unwrap();
        let run = ok(&springwing(dir.path(), &["run"], &[]));
        fs::write(&path, text).unwrap();
        assert!(run.contains(" 0 ran,"), "{other}: {run}");
    }
    // a caption template is the report's input: editing one changes the
    // report's key (it reruns, or is found in the shared store from an
    // earlier identical edit) and no figure stage's
    let key_of = |stage: &str| {
        let m: serde_json::Value = serde_json::from_slice(
            &fs::read(dir.path().join("reports/out/manifest.json")).unwrap(),
        )
        .unwrap();
        let entry = m["stages"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["stage"] == stage)
            .cloned();
        entry.unwrap()["key"].as_str().unwrap().to_string()
    };
    let (report_before, figure_before) = (key_of("report"), key_of("fig4_1d"));
    let template = reports.join("captions/ch4.typ");
    let text = fs::read_to_string(&template).unwrap();
    fs::write(
        &template,
        text.replace("Following §D.1.1:", "As §D.1.1 says:"),
    )
    .unwrap();
    let run = ok(&springwing(dir.path(), &["run"], &[]));
    let (report_edited, figure_edited) = (key_of("report"), key_of("fig4_1d"));
    fs::write(&template, text).unwrap();
    assert_ne!(report_before, report_edited, "{run}");
    assert_eq!(figure_before, figure_edited, "{run}");
    assert_eq!(summary_status(&run, "fig4_1d"), "cached", "{run}");
    let html = fs::read_to_string(dir.path().join("reports/out/html/index.html")).unwrap();
    assert!(
        html.contains("As §D.1.1 says:"),
        "the edited caption is not in the report"
    );
    ok(&springwing(dir.path(), &["run"], &[]));
    assert_eq!(key_of("report"), report_before);

    let library = reports.join("lib/figures.typ");
    let text = fs::read_to_string(&library).unwrap();
    fs::write(&library, format!("{text}\n// edited\n")).unwrap();
    let status = ok(&springwing(dir.path(), &["status"], &[]));
    fs::write(&library, text).unwrap();
    assert!(
        status.contains("report") && !status.contains(": 0 stale"),
        "{status}"
    );
}

#[test]
fn a_parameter_change_is_explained_by_status() {
    let dir = project();
    ok(&springwing(dir.path(), &["run", "fig1_9b"], &[]));
    let cfg = dir.path().join("pipeline.toml");
    let text = fs::read_to_string(&cfg)
        .unwrap()
        .replace("n_points = 41", "n_points = 51");
    fs::write(&cfg, text).unwrap();
    let status = ok(&springwing(dir.path(), &["status"], &[]));
    assert!(
        status.contains("stale  efficiency_theory")
            && status.contains("parameter n_points: 41 → 51"),
        "{status}"
    );
    assert!(
        status.contains("stale  fig1_9b")
            && status.contains("upstream `efficiency_theory` will rerun"),
        "{status}"
    );
}

#[test]
fn an_interrupted_run_publishes_nothing_partial_and_the_next_run_matches_a_clean_one() {
    let dir = project();
    let killed = springwing(
        dir.path(),
        &["run", "fig1_9b", "--jobs", "1"],
        &[("SPRINGWING_FAULT_ABORT", "fig1_9b")],
    );
    assert!(!killed.status.success());
    // The stage that died has no entry; the one before it does.
    let entries = dir.path().join(".springwing/cache/entries");
    let stages: Vec<String> = fs::read_dir(&entries)
        .unwrap()
        .map(|e| {
            let entry: serde_json::Value =
                serde_json::from_slice(&fs::read(e.unwrap().path().join("entry.json")).unwrap())
                    .unwrap();
            entry["stage"].as_str().unwrap().to_string()
        })
        .collect();
    assert_eq!(stages, ["efficiency_theory"]);
    assert!(!pdf(dir.path()).exists());

    let resumed = ok(&springwing(dir.path(), &["run"], &[]));
    assert_eq!(
        summary_status(&resumed, "efficiency_theory"),
        "cached",
        "{resumed}"
    );
    assert_eq!(summary_status(&resumed, "fig1_9b"), "ran", "{resumed}");
    assert!(
        fs::read_dir(dir.path().join(".springwing/cache/tmp"))
            .unwrap()
            .next()
            .is_none()
    );

    let clean = project();
    ok(&springwing(clean.path(), &["run"], &[]));
    assert_eq!(
        fs::read(pdf(dir.path())).unwrap(),
        fs::read(pdf(clean.path())).unwrap()
    );
}

#[test]
fn an_unknown_key_in_pipeline_toml_is_named_with_the_valid_ones() {
    let dir = project();
    let cfg = dir.path().join("pipeline.toml");
    let text = fs::read_to_string(&cfg).unwrap() + "\n[stages.efficiency_theory]\ngama_max = 0.4\n";
    fs::write(&cfg, text).unwrap();
    let out = springwing(dir.path(), &["status"], &[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown field `gama_max`")
            && err.contains("`gamma_max`")
            && err.contains("efficiency_theory"),
        "{err}"
    );
}

fn copy_out(root: &Path, to: &Path) {
    copy_dir(&root.join("reports/out"), to);
}

#[test]
fn diff_reports_exactly_what_a_parameter_change_moved_and_gates_on_tolerances() {
    let dir = shared_project();
    ok(&springwing(dir.path(), &["run"], &[]));
    let base = dir.path().join("base-out");
    copy_out(dir.path(), &base);
    let same = springwing(
        dir.path(),
        &[
            "diff",
            base.to_str().unwrap(),
            "--fail-on",
            "reports/tolerances.toml",
        ],
        &[],
    );
    let text = ok(&same);
    assert!(text.contains("Metrics that changed (0;"), "{text}");

    let cfg = dir.path().join("pipeline.toml");
    let text = fs::read_to_string(&cfg).unwrap() + "\n[stages.dsa]\nr3 = 700.0\n";
    fs::write(&cfg, text).unwrap();
    ok(&springwing(dir.path(), &["run"], &[]));
    let out = springwing(
        dir.path(),
        &[
            "diff",
            base.to_str().unwrap(),
            "--fail-on",
            "reports/tolerances.toml",
        ],
        &[],
    );
    let md = String::from_utf8_lossy(&out.stdout).to_string();
    assert_eq!(out.status.code(), Some(3), "{md}");
    assert!(md.contains("`fig3_3:t_peak_without_phase2_ms`"), "{md}");
    assert!(md.contains("parameter r3: 628.0 → 700.0"), "{md}");
    assert!(figure_row(&md, "fig3_3").contains("max Δ"), "{md}");
    // Stages that do not read the dSA parameters are not reported.
    assert!(!md.contains("`efficiency_theory"), "{md}");
    assert!(!md.contains("`fig1_9b`"), "{md}");
}

fn git(dir: &Path, args: &[&str]) {
    let out = Command::new("git")
        .args([
            "-c",
            "user.name=springwing",
            "-c",
            "user.email=test@springwing",
        ])
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "git {args:?}: {out:?}");
}

/// The figure row of `stage` in a diff's Markdown.
fn figure_row<'a>(md: &'a str, stage: &str) -> &'a str {
    let start = format!("| `{stage}` | ");
    md.lines()
        .find(|l| l.starts_with(&start) && l.contains("% of"))
        .unwrap_or_else(|| panic!("no pixel comparison for {stage} in\n{md}"))
}

#[test]
fn diff_between_git_revisions_compares_metrics_and_pixels() {
    // A git repository holding this very source tree and the shared-store
    // configuration, with one commit that changes a dSA parameter.
    let dir = shared_project();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    for part in springwing::source_tree::PARTS {
        let (from, to) = (repo.join(part), dir.path().join(part));
        if from.is_dir() {
            copy_dir(&from, &to);
        } else {
            fs::copy(&from, &to).unwrap();
        }
    }
    fs::write(
        dir.path().join(".gitignore"),
        "/.springwing/\n/reports/out/\n",
    )
    .unwrap();
    git(dir.path(), &["init", "-q"]);
    git(dir.path(), &["add", "-A"]);
    git(dir.path(), &["commit", "-q", "-m", "base"]);
    let cfg = dir.path().join("pipeline.toml");
    let text = fs::read_to_string(&cfg).unwrap() + "\n[stages.dsa]\nr3 = 700.0\n";
    fs::write(&cfg, text).unwrap();
    git(dir.path(), &["commit", "-q", "-am", "r3 = 700"]);

    let pdf_path = dir.path().join("diff.pdf");
    let out = springwing(
        dir.path(),
        &[
            "diff",
            "HEAD~1",
            "HEAD",
            "--no-build",
            "--pdf",
            pdf_path.to_str().unwrap(),
        ],
        &[],
    );
    let text = ok(&out);
    // Same source as this binary: each revision is run, not rebuilt.
    assert!(text.contains("same source as this binary"), "{text}");
    assert!(text.contains("parameter r3: 628.0 → 700.0"), "{text}");
    assert!(text.contains("`fig3_3:t_peak_without_phase2_ms`"), "{text}");
    assert!(!text.contains("`fig1_9b`"), "{text}");
    // The moved dSA curves change pixels, and the PDF shows the images.
    let row = figure_row(&text, "fig3_3");
    let percent: f64 = row
        .split("% of")
        .next()
        .unwrap()
        .rsplit("| ")
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert!(percent > 0.0 && percent < 100.0, "{row}");
    let pdf = pdf_text(&pdf_path);
    assert!(pdf.contains("fig3_3") && pdf.contains("diff"), "{pdf}");

    // `clean` removes the revision checkouts and git's record of them (called
    // as a function: the command would also empty the store the tests share).
    let review = dir.path().join(".springwing/review");
    assert_eq!(fs::read_dir(&review).unwrap().count(), 2);
    let removed = springwing::review::remove_checkouts(dir.path()).unwrap();
    assert_eq!(removed.len(), 2);
    assert!(!review.exists());
    let list = Command::new("git")
        .args(["worktree", "list"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&list.stdout).lines().count(), 1);
}

/// A digitised curve dropped into data/literature/molloy1987/ is fitted by
/// Eq C.1 (Fig C.2), recovering the parameters it was made with.
#[test]
fn a_user_supplied_stretch_hold_curve_is_fitted() {
    let dir = project();
    let lit = dir.path().join("data/literature/molloy1987");
    // Eq C.1 with K2 = 0.5, r2 = 800, K3 = 1, r3 = 60, K4 = 0.8, r4 = 6, c = 0.1.
    let csv: String = std::iter::once("time_s,tension\n".to_string())
        .chain((0..400).map(|i| {
            let t = i as f64 * 5e-4;
            let y =
                0.5 * (-800.0 * t).exp() + (1.0 - (-60.0 * t).exp()) + 0.8 * (-6.0 * t).exp() + 0.1;
            format!("{t},{y}\n")
        }))
        .collect();
    fs::write(lit.join("synthetic.csv"), csv).unwrap();
    fs::write(
        lit.join("curves.toml"),
        "[[curve]]\nname = \"synthetic\"\nfile = \"synthetic.csv\"\nwingbeat_hz = 100.0\nsource = \"test\"\n",
    )
    .unwrap();
    ok(&springwing(dir.path(), &["run", "fig_c3"], &[]));
    let manifest: serde_json::Value =
        serde_json::from_slice(&fs::read(dir.path().join("reports/out/manifest.json")).unwrap())
            .unwrap();
    let c2 = manifest["stages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["stage"] == "fig_c2")
        .unwrap();
    let r2 = c2["metrics"]["r_squared synthetic"].as_f64().unwrap();
    let r3 = c2["metrics"]["r3 synthetic"].as_f64().unwrap();
    assert!(r2 > 0.999, "{c2}");
    assert!((r3 - 60.0).abs() < 0.5, "{c2}");
    // Fig C.1 draws the listed trace in place of its placeholder
    ok(&springwing(dir.path(), &["run", "fig_c1"], &[]));
    let c1 = fs::read_to_string(dir.path().join("reports/out/figures/fig_c1.svg")).unwrap();
    assert!(
        c1.contains(">synthetic<") && !c1.contains("Not regenerated"),
        "{c1}"
    );

    // A malformed value is named with its file and line.
    fs::write(
        lit.join("synthetic.csv"),
        "time_s,tension\n0.0,1.0\n0.001,abc\n",
    )
    .unwrap();
    let out = springwing(dir.path(), &["run", "fig_c2"], &[]);
    let err =
        String::from_utf8_lossy(&out.stderr).to_string() + &String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success());
    assert!(
        err.contains("synthetic.csv line 3") && err.contains("tension"),
        "{err}"
    );
}

#[test]
fn bundles_of_two_runs_are_byte_identical() {
    // One from the shared store, one computed from scratch in its own store.
    let (a, b) = (shared_project(), project());
    ok(&springwing(a.path(), &["bundle"], &[]));
    ok(&springwing(b.path(), &["bundle"], &[]));
    let zip = |d: &Path| fs::read(d.join("reports/out/supplement.zip")).unwrap();
    assert_eq!(zip(a.path()), zip(b.path()));
    assert_eq!(
        fs::read(pdf(a.path())).unwrap(),
        fs::read(pdf(b.path())).unwrap()
    );
    let folder = a.path().join("reports/out/supplement");
    assert!(folder.join("figures/fig1_9b/figure.pdf").is_file());
    assert!(folder.join("figures/fig1_9b/data.csv").is_file());
    let csv = fs::read_to_string(folder.join("figures/fig1_9b/data.csv")).unwrap();
    assert!(
        csv.starts_with("gamma,N,eta\n"),
        "{}",
        &csv[..40.min(csv.len())]
    );
}

#[test]
fn ingest_turns_a_labs_own_logs_into_tables_and_lists_the_bad_ones() {
    let dir = project();
    let root = dir.path();
    ok(&springwing(root, &["lab", "--out", "raw"], &[]));
    let cfg = root.join("pipeline.toml");
    let text = fs::read_to_string(&cfg).unwrap();
    fs::write(&cfg, format!("raw_data = \"raw\"\n{text}")).unwrap();
    let sweep = root.join("raw/ch1_sweep");
    let mut logs: Vec<PathBuf> = fs::read_dir(&sweep)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    logs.sort();
    // one truncated log, one file that is no log at all
    let cut = fs::read(&logs[0]).unwrap();
    fs::write(&logs[0], &cut[..cut.len() / 2]).unwrap();
    fs::write(sweep.join("notes.mcap"), b"not a log").unwrap();
    // a second log with a trial id already taken, a link to nowhere, and a
    // link to the folder itself (not followed)
    fs::copy(&logs[1], sweep.join("zz_copy.mcap")).unwrap();
    std::os::unix::fs::symlink(root.join("nowhere.mcap"), sweep.join("dangling.mcap")).unwrap();
    std::os::unix::fs::symlink(&sweep, sweep.join("loop")).unwrap();
    // a log without the total inertia its analysis needs, and one whose
    // spring stiffness is a word: excluded, naming the key
    for (name, key, value) in [("no_i_t", "i_t", None), ("bad_k_s", "k_s", Some("stiff"))] {
        let mut raw = springwing_ingest::read_raw(&logs[2]).unwrap();
        match value {
            None => raw.metadata.remove(key),
            Some(v) => raw.metadata.insert(key.into(), v.into()),
        };
        raw.metadata.insert("trial_id".into(), name.into());
        let path = sweep.join(format!("{name}.mcap"));
        springwing_ingest::write_log(&path, &raw, &Default::default()).unwrap();
    }

    ok(&springwing(root, &["run", "ingest_ch1_sweep"], &[]));
    let status = ok(&springwing(
        root,
        &["status", "ingest_ch1_sweep", "--paths"],
        &[],
    ));
    let out = PathBuf::from(
        status
            .lines()
            .find_map(|l| l.strip_prefix("fresh  ingest_ch1_sweep"))
            .unwrap()
            .trim(),
    );
    let excl_path = out.join("exclusions.parquet");
    let excl = springwing::table::read(&excl_path).unwrap();
    let files = springwing::table::strs(&excl, "file", &excl_path).unwrap();
    let kinds = springwing::table::strs(&excl, "kind", &excl_path).unwrap();
    let cut_name = format!(
        "ch1_sweep/{}",
        logs[0].file_name().unwrap().to_string_lossy()
    );
    let mut found: Vec<(&str, &str)> = files
        .iter()
        .map(|f| f.as_str())
        .zip(kinds.iter().map(|k| k.as_str()))
        .collect();
    found.sort();
    let mut expected = vec![
        (cut_name.as_str(), "truncated"),
        ("ch1_sweep/dangling.mcap", "io"),
        ("ch1_sweep/notes.mcap", "corrupt"),
        ("ch1_sweep/zz_copy.mcap", "duplicate"),
        ("ch1_sweep/no_i_t.mcap", "missing_metadata"),
        ("ch1_sweep/bad_k_s.mcap", "invalid_metadata"),
    ];
    expected.sort();
    assert_eq!(found, expected, "{excl}");
    // reasons name files relative to the logs' folder, never this checkout's path
    let messages = springwing::table::strs(&excl, "message", &excl_path).unwrap();
    let here = root.to_string_lossy().to_string();
    assert!(messages.iter().all(|m| !m.contains(&here)), "{messages:?}");
    assert!(
        messages.iter().any(|m| m.contains(&cut_name)),
        "{messages:?}"
    );
    let fields = springwing::table::strs(&excl, "field", &excl_path).unwrap();
    assert!(
        fields.iter().any(|f| f == "i_t") && fields.iter().any(|f| f == "k_s"),
        "{fields:?}"
    );

    // every other log is a table, and a table holds exactly what its log holds
    let index_path = out.join("trials.parquet");
    let index = springwing::table::read(&index_path).unwrap();
    let tables = springwing::table::strs(&index, "file", &index_path).unwrap();
    let all_logs = springwing_ingest::list_logs(&sweep).unwrap();
    assert_eq!(tables.len(), all_logs.len() - 6);
    let good = &logs[1];
    let rel = good.strip_prefix(root.join("raw")).unwrap();
    let table = out.join("samples").join(rel.with_extension("parquet"));
    let from_table = springwing_ingest::read_table(&table).unwrap();
    let from_log = springwing_ingest::read_log(good).unwrap();
    assert_eq!(from_table.channels, from_log.channels);
    assert_eq!(from_table.metadata, from_log.metadata);

    // the analyses run on the tables; the truncated trial is simply absent
    ok(&springwing(root, &["run", "ch1_trials"], &[]));

    // a folder with no logs at all is an error of its own, naming the folder
    for log in springwing_ingest::list_logs(&sweep).unwrap() {
        fs::remove_file(log).unwrap();
    }
    let out = springwing(root, &["run", "ingest_ch1_sweep"], &[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no logs found in") && err.contains("ch1_sweep"),
        "{err}"
    );
}

/// Each stage's output digests in a run's manifest.
fn output_digests(root: &Path) -> std::collections::BTreeMap<String, serde_json::Value> {
    let manifest: serde_json::Value =
        serde_json::from_slice(&fs::read(root.join("reports/out/manifest.json")).unwrap()).unwrap();
    manifest["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            (
                s["stage"].as_str().unwrap().to_string(),
                s["outputs"].clone(),
            )
        })
        .collect()
}

#[test]
fn no_analysis_reads_the_twins_truth() {
    let dir = project();
    let root = dir.path();
    ok(&springwing(root, &["run"], &[]));
    let with_truth = output_digests(root);
    let recovery: serde_json::Value =
        serde_json::from_slice(&fs::read(root.join("reports/out/manifest.json")).unwrap()).unwrap();
    let rows = recovery["stages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["stage"] == "recovery")
        .unwrap()["metrics"]["rows"]
        .as_u64()
        .unwrap();
    assert!(rows > 0, "the quick run recovered nothing");

    // the twins write no truth; every stage that is not the lab's or a
    // reader of the truth is recomputed, and gives the same bytes
    let cfg = root.join("pipeline.toml");
    let text = fs::read_to_string(&cfg).unwrap();
    fs::write(&cfg, format!("{text}\n[stages.lab]\ntruth = false\n")).unwrap();
    let readers = [
        "recovery",
        "recovery_figures",
        "findings",
        "scorecard",
        "report",
    ];
    let analyses: Vec<String> = with_truth
        .keys()
        .filter(|s| !s.starts_with("lab_") && !readers.contains(&s.as_str()))
        .cloned()
        .collect();
    let mut args = vec!["run".to_string()];
    for a in &analyses {
        args.push("--force".into());
        args.push(a.clone());
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(&springwing(root, &args, &[]));
    let without = output_digests(root);
    for a in &analyses {
        assert_eq!(
            with_truth[a], without[a],
            "stage `{a}` changed without the truth"
        );
    }
    // and the truth really was absent
    assert_ne!(with_truth["recovery"], without["recovery"]);
}

#[test]
fn a_reader_that_stops_reading_ends_the_program_quietly() {
    let dir = project();
    // the read end is closed before the program writes its first line
    let mut child = Command::new(BIN)
        .arg("--root")
        .arg(dir.path())
        .arg("dag")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {err}", out.status);
    assert!(!err.contains("panicked"), "{err}");
}

/// Whether every file the manifest says was published holds the bytes it
/// lists for it.
fn published_agree(root: &Path) -> Result<(), String> {
    let out = root.join("reports/out");
    let manifest: serde_json::Value =
        serde_json::from_slice(&fs::read(out.join("manifest.json")).unwrap()).unwrap();
    for stage in manifest["stages"].as_array().unwrap() {
        for export in stage["exports"].as_array().unwrap() {
            let (output, dest) = (export[0].as_str().unwrap(), export[1].as_str().unwrap());
            let bytes = fs::read(out.join(dest)).map_err(|e| format!("{dest}: {e}"))?;
            if Some(blake3::hash(&bytes).to_hex().as_str()) != stage["outputs"][output].as_str() {
                return Err(format!("{dest} differs from the manifest"));
            }
        }
    }
    Ok(())
}

#[test]
fn a_run_killed_after_its_manifest_or_its_exports_leaves_nothing_disagreeing_unseen() {
    for point in ["@manifest", "@export"] {
        let dir = shared_project();
        let root = dir.path();
        ok(&springwing(root, &["run"], &[]));
        published_agree(root).unwrap();
        let cfg = root.join("pipeline.toml");
        let text = fs::read_to_string(&cfg)
            .unwrap()
            .replace("n_points = 41", "n_points = 51");
        fs::write(&cfg, text).unwrap();
        let killed = springwing(root, &["run"], &[("SPRINGWING_FAULT_ABORT", point)]);
        assert!(!killed.status.success(), "{point}");
        let status = ok(&springwing(root, &["status"], &[]));
        match point {
            // the new manifest beside the old files: status names each one
            "@manifest" => {
                let why = published_agree(root).unwrap_err();
                assert!(
                    status.contains("differs from the manifest"),
                    "{why}\n{status}"
                );
            }
            _ => {
                published_agree(root).unwrap();
                assert!(status.contains(": 0 stale"), "{status}");
            }
        }
        let resumed = ok(&springwing(root, &["run"], &[]));
        assert!(
            !resumed.contains(" ran "),
            "only exports were missing: {resumed}"
        );
        published_agree(root).unwrap();
        assert!(ok(&springwing(root, &["status"], &[])).contains(": 0 stale"));
    }
}

#[test]
fn status_gates_ci_and_dry_run_says_what_would_run_without_running_it() {
    let dir = project();
    let root = dir.path();
    let dry = ok(&springwing(root, &["run", "fig1_9b", "--dry-run"], &[]));
    assert!(
        dry.contains("would run  efficiency_theory") && dry.contains("never run"),
        "{dry}"
    );
    assert!(dry.contains("2 of 2 stages would run"), "{dry}");
    assert!(
        !root.join(".springwing/cache/entries").exists()
            || fs::read_dir(root.join(".springwing/cache/entries"))
                .unwrap()
                .next()
                .is_none()
    );

    let check = springwing(root, &["status", "fig1_9b", "--check"], &[]);
    assert_eq!(check.status.code(), Some(1), "stale stages fail the check");
    ok(&springwing(root, &["run", "fig1_9b"], &[]));
    let json = ok(&springwing(
        root,
        &["status", "fig1_9b", "--json", "--check"],
        &[],
    ));
    let rows: serde_json::Value = serde_json::from_str(&json).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert!(
        rows.iter()
            .all(|r| r["fresh"] == true && r["key"].is_string()),
        "{json}"
    );

    let mermaid = ok(&springwing(root, &["dag", "--format", "mermaid"], &[]));
    assert!(
        mermaid.starts_with("flowchart LR") && mermaid.contains("efficiency_theory -->|"),
        "{mermaid}"
    );
    let bash = ok(&springwing(root, &["completions", "bash"], &[]));
    assert!(bash.contains("springwing") && bash.contains("--dry-run"));
    let help = ok(&springwing(root, &["asr", "--help"], &[]));
    assert!(
        help.contains("ER") && help.contains("ARD") && help.contains("fitzjohn"),
        "{help}"
    );
    let tree = root.join("data/phylogeny/misof_2014_fig1_insecta_orders_dated.nwk");
    let states = root.join("data/phylogeny/tip_states.csv");
    let nexus = ok(&springwing(
        root,
        &[
            "asr",
            tree.to_str().unwrap(),
            states.to_str().unwrap(),
            "--nexus",
        ],
        &[],
    ));
    assert!(
        nexus.starts_with("#NEXUS") && nexus.contains("TREE reconstruction = [&R] ("),
        "{nexus}"
    );
}

#[test]
fn a_parameter_outside_its_range_is_refused_naming_stage_key_and_value() {
    // edits of the quick profile's own values (the profile these tests run),
    // and of a section the quick profile overrides: each error names the
    // file's line and table, the stage, the key and its value
    for (from, to, expected) in [
        (
            "amplitude_step_deg = 18.0",
            "amplitude_step_deg = 0.0",
            "pipeline.toml:48 [profile.quick.stages.ch1_simulation]: parameters of stage `ch1_sim_sweep`: `amplitude_step_deg` = 0: must be a positive finite number",
        ),
        (
            "window_s = 4.0",
            "window_s = 1000.0",
            "pipeline.toml:51 [profile.quick.stages.ch1_simulation]: parameters of stage `ch1_sim_sweep`: `window_s` = 1000: must not exceed `duration_s`",
        ),
        (
            "frequencies = 60",
            "frequencies = 1",
            "pipeline.toml:24 [profile.quick.stages.fig3_6]: parameters of stage `fig3_6`: `frequencies` = 1: must be at least 2",
        ),
        (
            "frequencies = 60",
            "frequencies = nan",
            "pipeline.toml:24 [profile.quick.stages.fig3_6]: parameters of stage `fig3_6`: `frequencies` = nan: must be a finite number",
        ),
        (
            "frequencies = 60",
            "frequencies = \"many\"",
            "pipeline.toml:24 [profile.quick.stages.fig3_6]: parameters of stage `fig3_6`: `frequencies` = \"many\": invalid type: string \"many\", expected usize",
        ),
        (
            // a wrong type in a section is reported even where the run's
            // profile overrides the key
            "crossflow_fit_periods = 5.0\n",
            "crossflow_fit_periods = 5.0\n[stages.ch1_simulation]\nwindow_s = \"ten\"\n",
            "pipeline.toml:71 [stages.ch1_simulation]: parameters of stage `ch1_sim_sweep`: `window_s` = \"ten\": invalid type: string \"ten\", expected f64",
        ),
    ] {
        let dir = project();
        let cfg = dir.path().join("pipeline.toml");
        let text = fs::read_to_string(&cfg).unwrap();
        assert!(text.contains(from), "{from}");
        fs::write(&cfg, text.replacen(from, to, 1)).unwrap();
        let out = springwing(dir.path(), &["params"], &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{to} accepted");
        assert!(err.contains(expected), "{err}");
    }
}

#[test]
fn notices_reach_a_log_and_an_output_directory_that_is_a_file_is_named() {
    // stdout and stderr are pipes here, as in CI: the notices must still show
    let dir = project();
    ok(&springwing(dir.path(), &["run", "fig1_9b"], &[]));
    let paths = ok(&springwing(
        dir.path(),
        &["status", "--paths", "efficiency_theory"],
        &[],
    ));
    let outputs = paths
        .split_whitespace()
        .find(|w| w.ends_with("/outputs"))
        .unwrap_or_else(|| panic!("no entry path in {paths}"));
    let mut bytes = fs::read(Path::new(outputs).join("curves.parquet")).unwrap();
    bytes.push(0);
    fs::write(Path::new(outputs).join("curves.parquet"), bytes).unwrap();
    let out = springwing(dir.path(), &["run", "fig1_9b"], &[]);
    ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("corrupt efficiency_theory: curves.parquet")
            && err.contains("recomputing")
            && err.contains("ran     efficiency_theory")
            && err.contains("(cached entry is corrupt"),
        "{err}"
    );

    fs::write(dir.path().join("blocked"), "a file").unwrap();
    let cfg = dir.path().join("pipeline.toml");
    let text = fs::read_to_string(&cfg).unwrap();
    fs::write(&cfg, format!("out_dir = \"blocked\"\n{text}")).unwrap();
    let out = springwing(dir.path(), &["run", "fig1_9b"], &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains(&format!(
            "creating directory {}",
            dir.path().join("blocked").display()
        )),
        "{err}"
    );
}

#[test]
fn an_ensemble_member_is_the_plain_run_of_its_seed_and_a_rerun_recomputes_nothing() {
    let dir = project();
    let root = dir.path();
    let out = ok(&springwing(
        root,
        &["ensemble", "--seeds", "2", "--first-seed", "41", "fig1_3"],
        &[],
    ));
    let csv = fs::read_to_string(root.join("reports/out/ensemble/ensemble.csv")).unwrap();
    assert!(out.contains("ensemble of 2 seeds"), "{out}");
    let rows: Vec<Vec<String>> = csv::Reader::from_reader(csv.as_bytes())
        .records()
        .map(|r| r.unwrap().iter().map(str::to_string).collect())
        .collect();
    // the spring's stiffness is measured through each seed's noise: it spreads
    let k = rows
        .iter()
        .find(|r| r[1] == "spring_tests" && r[2] == "k_static_K2")
        .unwrap_or_else(|| panic!("{csv}"));
    assert_eq!(k[3], "2");
    assert!(k[5].parse::<f64>().unwrap() > 0.0, "{k:?}");
    // a finding holds in a share of the seeds
    let finding = rows.iter().find(|r| r[0] == "finding").unwrap();
    assert!(
        ["0.0", "0.5", "1.0"].contains(&finding[8].as_str()),
        "{finding:?}"
    );
    // the ensemble's report: its tables, the findings' shares, and no
    // scorecard rows (the scorecard is not among the targets)
    let pdf = pdf_text(&root.join("reports/out/ensemble/ensemble.pdf"));
    assert!(pdf.contains("Seed ensemble: 2 seeds"), "{pdf}");
    assert!(pdf.contains("Of 0 predicted rows"), "{pdf}");
    let share = format!("{} % of 2", 100.0 * finding[8].parse::<f64>().unwrap());
    assert!(
        pdf.contains("Table E.2") && pdf.contains(&share),
        "{share}: {pdf}"
    );

    // the plain run with the second seed finds every stage computed
    let cfg = root.join("pipeline.toml");
    let text = fs::read_to_string(&cfg).unwrap();
    let seeded = text.replacen("seed = 20230601", "seed = 42", 1);
    assert_ne!(seeded, text);
    fs::write(&cfg, seeded).unwrap();
    let plain = ok(&springwing(root, &["run", "fig1_3"], &[]));
    assert!(plain.contains(" 0 ran,"), "{plain}");
    // and so does the same ensemble again (an interrupted one resumes)
    fs::write(&cfg, text).unwrap();
    let again = ok(&springwing(
        root,
        &["ensemble", "--seeds", "2", "--first-seed", "41", "fig1_3"],
        &[],
    ));
    assert_eq!(again.matches(" 0 ran,").count(), 2, "{again}");
    assert_eq!(
        fs::read_to_string(root.join("reports/out/ensemble/ensemble.csv")).unwrap(),
        csv
    );
}

#[test]
fn a_killed_ensemble_resumes_without_recomputing_its_finished_members() {
    let dir = project();
    let root = dir.path();
    let args = ["ensemble", "--seeds", "3", "--first-seed", "70", "fig1_3"];
    // killed as by `kill -9` after the second member
    let killed = springwing(root, &args, &[("SPRINGWING_FAULT_ABORT", "@member-71")]);
    assert!(!killed.status.success());
    assert!(!root.join("reports/out/ensemble/ensemble.csv").exists());
    let resumed = ok(&springwing(root, &args, &[]));
    // members 70 and 71 come from the cache; only 72 computes
    let members: Vec<&str> = resumed.lines().filter(|l| l.contains(" ran,")).collect();
    assert_eq!(members.len(), 3, "{resumed}");
    assert!(
        members[0].contains(" 0 ran,") && members[1].contains(" 0 ran,"),
        "{resumed}"
    );
    assert!(!members[2].contains(" 0 ran,"), "{resumed}");
    assert!(root.join("reports/out/ensemble/ensemble.csv").is_file());
}

#[test]
fn an_ensemble_through_slurm_equals_the_local_one_and_resubmits_only_what_is_missing() {
    // a real single-node SLURM (tools/slurm-up.sh; .ci/run starts it and
    // sets SPRINGWING_REQUIRE_SLURM, so there it cannot be skipped)
    let up = Command::new("sinfo").arg("-h").output();
    if !up.as_ref().is_ok_and(|o| o.status.success()) {
        assert!(
            std::env::var_os("SPRINGWING_REQUIRE_SLURM").is_none(),
            "SLURM is required here but `sinfo` fails: start it with tools/slurm-up.sh and export SLURM_CONF"
        );
        println!("SKIPPED: no SLURM cluster answers (tools/slurm-up.sh starts one)");
        return;
    }
    println!("running against SLURM");
    let args = ["ensemble", "--seeds", "3", "--first-seed", "900", "fig1_3"];
    let local = project();
    ok(&springwing(local.path(), &args, &[]));
    let cluster = project();
    let mut slurm_args = args.to_vec();
    slurm_args.extend(["--executor", "slurm"]);
    let out = ok(&springwing(cluster.path(), &slurm_args, &[]));
    assert!(out.contains("submitting 3 of 3 members to SLURM"), "{out}");
    let table = |dir: &tempfile::TempDir| {
        fs::read_to_string(dir.path().join("reports/out/ensemble/ensemble.csv")).unwrap()
    };
    assert_eq!(table(&cluster), table(&local));
    for i in 0..3 {
        let log = cluster
            .path()
            .join(format!("reports/out/ensemble/slurm/task-{i}.log"));
        assert!(
            fs::read_to_string(&log).unwrap().contains(" ran,"),
            "{}",
            log.display()
        );
    }
    // run again: every member is computed, nothing is submitted
    let again = ok(&springwing(cluster.path(), &slurm_args, &[]));
    assert!(again.contains("nothing to submit"), "{again}");
}

#[test]
fn a_study_lists_the_metrics_its_values_move_and_refuses_a_bad_value() {
    let dir = project();
    let root = dir.path();
    let out = ok(&springwing(
        root,
        &["study", "--set", "dsa.kappa=0.1,0.2", "fig3_3"],
        &[],
    ));
    assert!(out.contains("study of 2 points"), "{out}");
    let csv = fs::read_to_string(root.join("reports/out/study/study.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("stage,metric,dsa.kappa=0.1,dsa.kappa=0.2")
    );
    // the peak of the stretch-activation response moves with κ = r4/r3
    let peak = csv
        .lines()
        .find(|l| l.starts_with("fig3_3,t_peak_without_phase2_ms,"))
        .unwrap_or_else(|| panic!("{csv}"));
    let v: Vec<f64> = peak
        .split(',')
        .skip(2)
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(v[1] < v[0], "{peak}");
    // each point is the plain run with that value: the second point, set in
    // the file, recomputes nothing
    let cfg = root.join("pipeline.toml");
    let text = fs::read_to_string(&cfg).unwrap();
    fs::write(
        &cfg,
        format!("{text}\n[profile.quick.stages.dsa]\nkappa = 0.2\n"),
    )
    .unwrap();
    let plain = ok(&springwing(root, &["run", "fig3_3"], &[]));
    assert!(plain.contains(" 0 ran,"), "{plain}");
    fs::write(&cfg, text).unwrap();
    let bad = springwing(root, &["study", "--set", "dsa.kappa=-1", "fig3_3"], &[]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("`kappa` = -1: must be a positive finite number"),
        "{err}"
    );
}

#[test]
fn muscle_times_a_real_recording_and_names_a_malformed_one() {
    let dir = project();
    let root = dir.path();
    let twitch = root.join("data/recordings/aurora/twitch.ddf");
    let table = ok(&springwing(
        root,
        &["muscle", twitch.to_str().unwrap()],
        &[],
    ));
    // workloopR's published timing of the same file
    assert!(
        table.contains("peak                  0.1141     412.4495"),
        "{table}"
    );
    let json = ok(&springwing(
        root,
        &[
            "muscle",
            twitch.to_str().unwrap(),
            "--rising",
            "50",
            "--json",
        ],
        &[],
    ));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["experiment"], "twitch");
    assert_eq!(v["timing"]["rising"][0]["time_s"], 0.107);
    let bad = root.join("data/recordings/aurora/bad/non-numeric.ddf");
    let out = springwing(root, &["muscle", bad.to_str().unwrap()], &[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("non-numeric.ddf: line") && err.contains("is not a number"),
        "{err}"
    );
}

#[test]
fn import_turns_aurora_recordings_into_logs_and_names_a_malformed_one() {
    let dir = project();
    let root = dir.path();
    let map = root.join("lever.toml");
    fs::write(
        &map,
        "experiment = \"aurora_lever\"\nrig = \"lever\"\n\
         [[channel]]\ncolumn = \"AI0\"\ntopic = \"/lever/length\"\nkind = \"scalar\"\nunit = \"mm\"\n\
         [[channel]]\ncolumn = \"AI1\"\ntopic = \"/lever/force\"\nkind = \"scalar\"\nunit = \"mN\"\n",
    )
    .unwrap();
    let aurora = root.join("data/recordings/aurora");
    let good: Vec<String> = ["twitch.ddf", "tetanus.ddf", "workloop.ddf"]
        .iter()
        .map(|f| aurora.join(f).to_string_lossy().into_owned())
        .collect();
    let mut args = vec![
        "import",
        "--map",
        map.to_str().unwrap(),
        "--out",
        "imported",
    ];
    args.extend(good.iter().map(String::as_str));
    let out = ok(&springwing(root, &args, &[]));
    assert!(out.contains("import: 3 logs"), "{out}");
    for stem in ["twitch", "tetanus", "workloop"] {
        let log = root.join(format!("imported/aurora_lever/{stem}.mcap"));
        let trial = springwing_ingest::read_log(&log).unwrap();
        assert_eq!(trial.metadata["trial_id"], stem);
    }
    let bad = aurora.join("bad/non-numeric.ddf");
    let out = import(root, &map, "bad", &bad);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("non-numeric.ddf"),
        "{err}"
    );
    assert!(!root.join("bad").exists());
}

#[test]
fn muscle_cuts_a_work_loop_as_asked_and_refuses_a_bad_range() {
    let dir = project();
    let root = dir.path();
    let wl = root.join("data/recordings/aurora/workloop.ddf");
    let json = ok(&springwing(
        root,
        &[
            "muscle",
            wl.to_str().unwrap(),
            "--gear-ratio",
            "2",
            "--cycle-def",
            "p2p",
            "--cycles",
            "3:5",
            "--json",
        ],
        &[],
    ));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["cycle_def"], "p2p");
    let cycles = v["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 3);
    // workloopR's analyze_workloop example: cycle A 0.002785397 J
    let w = cycles[0]["work_j"].as_f64().unwrap();
    assert!((w - 0.002785397).abs() < 5e-7 * 0.002785397, "{w}");
    assert_eq!(cycles[0]["number"], 3);
    for bad in [&["--cycles", "5:3"][..], &["--cycle-def", "peak"][..]] {
        let mut args = vec!["muscle", wl.to_str().unwrap()];
        args.extend_from_slice(bad);
        let out = springwing(root, &args, &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{bad:?}");
        assert!(
            err.contains("runs backwards") || err.contains("p2p"),
            "{bad:?}: {err}"
        );
    }
}

#[test]
fn import_turns_a_scipy_written_mat_log_into_a_log_and_names_a_v73_file() {
    let dir = project();
    let root = dir.path();
    let fixtures =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../stages/ingest/tests/fixtures/mat");
    let map = root.join("matlab.toml");
    fs::write(
        &map,
        "experiment = \"matlab_lever\"\nrig = \"lever\"\n[time]\ncolumn = \"t\"\nunit = \"s\"\n\
         [[channel]]\ncolumn = \"data(:,2)\"\ntopic = \"/lever/length\"\nkind = \"scalar\"\nunit = \"mm\"\n\
         [[channel]]\ncolumn = \"force_mN\"\ntopic = \"/lever/force\"\nkind = \"scalar\"\nunit = \"N\"\nscale = 0.001\n",
    )
    .unwrap();
    let v7 = fixtures.join("lever_v7.mat");
    let out = ok(&import(root, &map, "imported", &v7));
    assert!(out.contains("import: 1 logs"), "{out}");
    let trial =
        springwing_ingest::read_log(&root.join("imported/matlab_lever/lever_v7.mcap")).unwrap();
    assert_eq!(trial.metadata["trial_id"], "lever_v7");
    let want: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(fixtures.join("expected.json")).unwrap()).unwrap();
    let force = trial
        .channels
        .iter()
        .find(|c| c.topic == "/lever/force")
        .unwrap();
    assert_eq!(force.unit, "N");
    let f0 = want["force_mN"][0].as_f64().unwrap();
    assert!(
        (force.values[0] - f0 * 1e-3).abs() < 1e-6 * f0,
        "{}",
        force.values[0]
    );
    let v73 = fixtures.join("bad/v73.mat");
    let out = import(root, &map, "bad", &v73);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("v73.mat") && err.contains("v7.3"),
        "{err}"
    );
    assert!(!root.join("bad").exists());
}
