//! The engine on a small DAG of test stages: caching, reruns and their reasons,
//! corruption, bad parameters.
//!
//!   data/raw.txt ─▶ source ─▶ left ──┐
//!                        └──▶ right ─┴─▶ join        lone (no inputs)

use std::fs;
use std::path::Path;

use anyhow::Result;
use serde::{Deserialize, Serialize};
use springwing::config::Config;
use springwing::engine::{Outcome, Project, RunOptions, Standing};
use springwing::stage::{Ctx, NoParams, Params, Stage};

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Scale {
    factor: i64,
}
impl Default for Scale {
    fn default() -> Self {
        Scale { factor: 2 }
    }
}
impl Params for Scale {
    fn check(&self) -> springwing::rules::Rule {
        Ok(())
    }
}

fn read_num(path: &Path) -> Result<i64> {
    Ok(fs::read_to_string(path)?.trim().parse()?)
}

fn source(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let n = read_num(ctx.path("data/raw.txt")?)?;
    fs::write(ctx.output("n.txt")?, n.to_string())?;
    Ok(())
}
fn left(ctx: &Ctx, p: &Scale) -> Result<()> {
    let n = read_num(ctx.input("source", "n.txt")?)?;
    fs::write(ctx.output("n.txt")?, (n * p.factor).to_string())?;
    Ok(())
}
fn right(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let n = read_num(ctx.input("source", "n.txt")?)?;
    fs::write(ctx.output("n.txt")?, (n + 1).to_string())?;
    Ok(())
}
fn join(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let a = read_num(ctx.input("left", "n.txt")?)?;
    let b = read_num(ctx.input("right", "n.txt")?)?;
    ctx.metric("sum", a + b)?;
    fs::write(ctx.output("n.txt")?, (a + b).to_string())?;
    Ok(())
}
fn lone(ctx: &Ctx, p: &Scale) -> Result<()> {
    fs::write(ctx.output("n.txt")?, p.factor.to_string())?;
    Ok(())
}

fn stages() -> Vec<Stage> {
    vec![
        Stage::new("source", file!(), source)
            .path("data/raw.txt", &[])
            .outputs(&["n.txt"]),
        Stage::new("left", file!(), left)
            .input("source", "n.txt")
            .outputs(&["n.txt"]),
        Stage::new("right", file!(), right)
            .input("source", "n.txt")
            .outputs(&["n.txt"]),
        Stage::new("join", file!(), join)
            .input("left", "n.txt")
            .input("right", "n.txt")
            .outputs(&["n.txt"]),
        Stage::new("lone", file!(), lone).outputs(&["n.txt"]),
    ]
}

fn project(root: &Path, toml: &str) -> Result<Project> {
    Project::new(root, Config::parse(toml)?, None, stages())
}

fn run(p: &Project) -> Vec<Outcome> {
    let all = p.all_names();
    p.run(
        &all,
        &RunOptions {
            jobs: 2,
            shared: false,
            force: vec![],
            verify: false,
            quiet: true,
        },
    )
    .unwrap()
}

fn ran(outcomes: &[Outcome]) -> Vec<String> {
    let mut v: Vec<String> = outcomes
        .iter()
        .filter(|o| o.status == springwing::engine::Status::Ran)
        .map(|o| o.stage.clone())
        .collect();
    v.sort();
    v
}

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    fs::create_dir_all(dir.path().join("data")).unwrap();
    fs::write(dir.path().join("data/raw.txt"), "5").unwrap();
    dir
}

fn join_value(p: &Project, outcomes: &[Outcome]) -> i64 {
    let key = &outcomes.iter().find(|o| o.stage == "join").unwrap().key;
    read_num(&p.store.outputs_dir(key).join("n.txt")).unwrap()
}

#[test]
fn second_run_executes_nothing() {
    let dir = setup();
    let p = project(dir.path(), "").unwrap();
    let first = run(&p);
    assert_eq!(ran(&first).len(), 5);
    assert_eq!(join_value(&p, &first), 5 * 2 + 6);
    let second = run(&p);
    assert!(ran(&second).is_empty(), "reran {:?}", ran(&second));
    assert!(
        p.status(&p.all_names())
            .unwrap()
            .iter()
            .all(|(_, s)| matches!(s, Standing::Fresh { .. }))
    );
}

#[test]
fn a_parameter_change_reruns_exactly_its_downstream_and_says_why() {
    let dir = setup();
    run(&project(dir.path(), "").unwrap());
    let p = project(dir.path(), "[stages.left]\nfactor = 3\n").unwrap();
    let status = p.status(&p.all_names()).unwrap();
    let stale: Vec<&(String, Standing)> = status
        .iter()
        .filter(|(_, s)| matches!(s, Standing::Stale { .. }))
        .collect();
    assert_eq!(
        stale.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(),
        ["left", "join"]
    );
    let Standing::Stale { reasons } = &stale[0].1 else {
        unreachable!()
    };
    let reasons: Vec<String> = reasons.iter().map(|r| r.to_string()).collect();
    assert_eq!(reasons, ["parameter factor: 2 → 3".to_string()]);
    let outcomes = run(&p);
    assert_eq!(ran(&outcomes), ["join", "left"]);
    assert_eq!(join_value(&p, &outcomes), 5 * 3 + 6);
}

#[test]
fn touching_a_raw_input_reruns_exactly_its_dependents() {
    let dir = setup();
    let p = project(dir.path(), "").unwrap();
    run(&p);
    fs::write(dir.path().join("data/raw.txt"), "7").unwrap();
    let status = p.status(&p.all_names()).unwrap();
    let (_, s) = status.iter().find(|(n, _)| n == "source").unwrap();
    assert!(
        matches!(s, Standing::Stale { reasons } if reasons[0].to_string().starts_with("input data/raw.txt changed")),
        "{s:?}"
    );
    let outcomes = run(&p);
    assert_eq!(ran(&outcomes), ["join", "left", "right", "source"]);
    assert_eq!(join_value(&p, &outcomes), 7 * 2 + 8);
}

#[test]
fn an_unchanged_output_stops_the_rerun() {
    // Rewriting the raw file with the same bytes changes nothing downstream.
    let dir = setup();
    let p = project(dir.path(), "").unwrap();
    run(&p);
    fs::write(dir.path().join("data/raw.txt"), "5").unwrap();
    assert!(ran(&run(&p)).is_empty());
}

#[test]
fn a_corrupt_entry_is_detected_and_recomputed() {
    let dir = setup();
    let p = project(dir.path(), "").unwrap();
    let first = run(&p);
    let key = first
        .iter()
        .find(|o| o.stage == "left")
        .unwrap()
        .key
        .clone();
    fs::write(p.store.outputs_dir(&key).join("n.txt"), "999").unwrap();
    let status = p.status(&p.all_names()).unwrap();
    let (_, s) = status.iter().find(|(n, _)| n == "left").unwrap();
    assert!(
        matches!(s, Standing::Stale { reasons } if reasons[0].to_string().contains("corrupt")),
        "{s:?}"
    );
    let second = run(&p);
    assert_eq!(ran(&second), ["left"]);
    assert_eq!(join_value(&p, &second), 16);
}

#[test]
fn unknown_parameter_key_names_it_and_lists_the_valid_ones() {
    let dir = setup();
    let err = project(dir.path(), "[stages.left]\nfactr = 3\n")
        .err()
        .unwrap();
    let msg = format!("{err:#}");
    assert!(
        msg.contains("unknown field `factr`") && msg.contains("`factor`"),
        "{msg}"
    );
    let err = project(dir.path(), "[stages.nothere]\nx = 1\n")
        .err()
        .unwrap();
    let msg = format!("{err:#}");
    assert!(
        msg.contains("[stages.nothere]") && msg.contains("left"),
        "{msg}"
    );
}

#[test]
fn a_failing_stage_skips_its_dependents_and_keeps_the_rest() {
    let dir = setup();
    fs::write(dir.path().join("data/raw.txt"), "not a number").unwrap();
    let p = project(dir.path(), "").unwrap();
    let all = p.all_names();
    let err = p
        .run(
            &all,
            &RunOptions {
                jobs: 2,
                shared: false,
                force: vec![],
                verify: false,
                quiet: true,
            },
        )
        .unwrap_err();
    let msg = format!("{err:#}");
    assert!(
        msg.contains("source") && msg.contains("skipped: upstream `source` failed"),
        "{msg}"
    );
    // The independent stage still completed and is cached.
    let status = p.status(&["lone".to_string()]).unwrap();
    assert!(matches!(status[0].1, Standing::Fresh { .. }));
    assert!(
        fs::read_dir(p.store.root().join("tmp"))
            .unwrap()
            .next()
            .is_none(),
        "failed work left behind"
    );
}

#[test]
fn forcing_a_stage_reruns_it_even_when_cached() {
    let dir = setup();
    let p = project(dir.path(), "").unwrap();
    run(&p);
    let all = p.all_names();
    let outcomes = p
        .run(
            &all,
            &RunOptions {
                jobs: 1,
                shared: false,
                force: vec!["right".into()],
                verify: false,
                quiet: true,
            },
        )
        .unwrap();
    assert_eq!(ran(&outcomes), ["right"]);
}

fn panics(_: &Ctx, p: &Scale) -> Result<()> {
    if p.factor == 0 {
        panic!("attempt to divide by zero factor");
    }
    Ok(())
}

#[test]
fn a_panicking_stage_fails_cleanly_and_releases_the_store() {
    let dir = setup();
    let mut all = stages();
    all.push(Stage::new("panics", file!(), panics).outputs(&[]));
    let p = Project::new(
        dir.path(),
        Config::parse("[stages.panics]\nfactor = 0\n").unwrap(),
        None,
        all,
    )
    .unwrap();
    let names = p.all_names();
    for jobs in [1, 2] {
        let err = p
            .run(
                &names,
                &RunOptions {
                    jobs,
                    shared: false,
                    force: vec![],
                    verify: false,
                    quiet: true,
                },
            )
            .unwrap_err();
        let msg = format!("{err:#}");
        assert!(
            msg.contains("panics: panicked: attempt to divide by zero factor"),
            "{msg}"
        );
        // the other stages completed, and nothing half-written is left
        let status = p.status(&["join".to_string()]).unwrap();
        assert!(
            status
                .iter()
                .all(|(_, s)| matches!(s, Standing::Fresh { .. }))
        );
        assert!(
            fs::read_dir(p.store.root().join("tmp"))
                .unwrap()
                .next()
                .is_none(),
            "panicked work left behind"
        );
    }
}

#[test]
fn damaged_bytes_of_an_exported_output_are_recomputed_not_published() {
    let dir = setup();
    // stages() ends with join and lone: export join's sum
    let mut all = stages();
    let lone = all.pop().unwrap();
    let join = all.pop().unwrap();
    all.push(join.export("n.txt", "sum.txt"));
    all.push(lone);
    let p = Project::new(dir.path(), Config::parse("").unwrap(), None, all).unwrap();
    let first = run(&p);
    let out = dir.path().join("reports/out/sum.txt");
    assert_eq!(fs::read_to_string(&out).unwrap(), "16");
    // same size, same mtime, other bytes: only a re-hash can tell
    let key = &first.iter().find(|o| o.stage == "join").unwrap().key;
    let cached = p.store.outputs_dir(key).join("n.txt");
    let mtime = fs::metadata(&cached).unwrap().modified().unwrap();
    fs::write(&cached, "61").unwrap();
    fs::File::options()
        .write(true)
        .open(&cached)
        .unwrap()
        .set_modified(mtime)
        .unwrap();
    fs::remove_file(&out).unwrap();
    let second = run(&p);
    assert_eq!(ran(&second), ["join"]);
    assert_eq!(fs::read_to_string(&out).unwrap(), "16");
}

static STARTED: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

fn noting(ctx: &Ctx, _: &NoParams) -> Result<()> {
    STARTED.lock().unwrap().push(ctx.stage.clone());
    fs::write(ctx.output("n.txt")?, "1")?;
    Ok(())
}

#[test]
fn one_worker_starts_the_longest_chain_first() {
    // lone is listed first, but source heads a chain of three stages
    let dir = setup();
    let s = |name: &str, ups: &[&str]| {
        ups.iter()
            .fold(Stage::new(name, file!(), noting), |st, u| {
                st.input(u, "n.txt")
            })
            .outputs(&["n.txt"])
    };
    let all = vec![
        s("lone", &[]),
        s("source", &[]),
        s("left", &["source"]),
        s("right", &["source"]),
        s("join", &["left", "right"]),
    ];
    let p = Project::new(dir.path(), Config::parse("").unwrap(), None, all).unwrap();
    p.run(
        &p.all_names(),
        &RunOptions {
            jobs: 1,
            shared: false,
            force: vec![],
            verify: false,
            quiet: true,
        },
    )
    .unwrap();
    assert_eq!(
        *STARTED.lock().unwrap(),
        ["source", "left", "right", "lone", "join"]
    );
}

#[test]
fn runs_sharing_the_store_compute_each_entry_once_and_agree() {
    // four runs at once on one store, as the members of an ensemble on a
    // shared file system: each entry is computed by exactly one of them
    let dir = setup();
    let root = dir.path().to_path_buf();
    let barrier = std::sync::Arc::new(std::sync::Barrier::new(4));
    let handles: Vec<_> = (0..4)
        .map(|_| {
            let (root, barrier) = (root.clone(), barrier.clone());
            std::thread::spawn(move || {
                let p = project(&root, "").unwrap();
                barrier.wait();
                let outcomes = p
                    .run(
                        &p.all_names(),
                        &RunOptions {
                            jobs: 2,
                            shared: true,
                            force: vec![],
                            verify: false,
                            quiet: true,
                        },
                    )
                    .unwrap();
                (ran(&outcomes), join_value(&p, &outcomes))
            })
        })
        .collect();
    let results: Vec<(Vec<String>, i64)> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    let mut computed: Vec<String> = results.iter().flat_map(|(r, _)| r.clone()).collect();
    computed.sort();
    assert_eq!(computed, ["join", "left", "lone", "right", "source"]);
    assert!(results.iter().all(|(_, v)| *v == 16), "{results:?}");
    // a plain run afterwards takes the store alone and finds everything
    let p = project(&root, "").unwrap();
    assert!(ran(&run(&p)).is_empty());
}
