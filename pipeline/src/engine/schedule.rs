//! Running a set of stages: a fixed pool of workers takes ready stages (all
//! upstream done) in order of the work below them, runs or reuses each, and
//! skips the dependents of a failed one.

use std::collections::{BTreeMap, HashMap};
use std::sync::{Condvar, Mutex};

use anyhow::{Result, anyhow, bail};

use super::manifest::{RunLog, print_summary};
use super::{Outcome, Project, RunOptions, Status};

/// The state the workers share: what is left, what runs, what ended.
struct Sched {
    pending: Vec<String>,
    running: usize,
    /// Finished stages' output digests and keys.
    done: HashMap<String, BTreeMap<String, String>>,
    keys: HashMap<String, String>,
    /// Failed or skipped stages, with why.
    failed: BTreeMap<String, String>,
    outcomes: Vec<Outcome>,
}

/// What one run shares between its workers.
struct Shared<'a> {
    sched: Mutex<Sched>,
    wake: Condvar,
    prio: HashMap<String, f64>,
    opts: &'a RunOptions,
    multi: indicatif::MultiProgress,
    log: RunLog,
}

impl Project {
    /// Runs `targets` and their dependencies; returns every stage's outcome.
    pub fn run(&self, targets: &[String], opts: &RunOptions) -> Result<Vec<Outcome>> {
        for f in &opts.force {
            self.stage(f)?;
        }
        let order = self.topo_order(targets)?;
        let prio = self.priorities(&order);
        let _lock = if opts.shared {
            self.store.lock_shared()?
        } else {
            self.store.lock(true)?
        };
        let log = RunLog::open(&self.store.root().join("../runs"))?;
        let multi = indicatif::MultiProgress::new();
        if opts.quiet {
            multi.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(opts.jobs.max(1))
            .build_global();
        let shared = Shared {
            sched: Mutex::new(Sched {
                pending: order.clone(),
                running: 0,
                done: HashMap::new(),
                keys: HashMap::new(),
                failed: BTreeMap::new(),
                outcomes: Vec::new(),
            }),
            wake: Condvar::new(),
            prio,
            opts,
            multi,
            log,
        };
        std::thread::scope(|scope| {
            for _ in 0..opts.jobs.max(1) {
                scope.spawn(|| self.worker(&shared));
            }
        });
        let s = shared.sched.into_inner().unwrap();
        self.conclude(&order, s, opts, &shared.log)
    }

    /// One worker: takes the next ready stage, runs it, records how it
    /// ended, until nothing is left that can run.
    fn worker(&self, sh: &Shared) {
        loop {
            let mut s = sh.sched.lock().unwrap();
            let next = loop {
                if let Some(name) = self.take_ready(&mut s, &sh.prio) {
                    s.running += 1;
                    break Some(name);
                }
                if s.pending.is_empty() || s.running == 0 {
                    break None;
                }
                s = sh.wake.wait(s).unwrap();
            };
            let Some(name) = next else {
                sh.wake.notify_all();
                return;
            };
            let upstream: HashMap<String, BTreeMap<String, String>> = {
                let st = self.stage(&name).unwrap();
                st.upstream()
                    .map(|u| (u.to_string(), s.done[u].clone()))
                    .collect()
            };
            let up_keys: HashMap<String, String> = s.keys.clone();
            drop(s);
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                self.run_one(&name, &upstream, &up_keys, sh.opts, &sh.multi, &sh.log)
            }))
            .unwrap_or_else(|panic| Err(anyhow!("panicked: {}", super::panic_message(&*panic))));
            let mut s = sh.sched.lock().unwrap();
            s.running -= 1;
            match result {
                Ok(outcome) => {
                    s.done.insert(name.clone(), outcome.outputs.clone());
                    s.keys.insert(name.clone(), outcome.key.clone());
                    s.outcomes.push(outcome);
                }
                Err(e) => {
                    let msg = format!("{e:#}");
                    super::say(&sh.multi, format!("  FAILED  {name}: {msg}"));
                    sh.log.event(
                        &serde_json::json!({"event": "failed", "stage": name, "error": msg}),
                    );
                    s.failed.insert(name, msg);
                }
            }
            drop(s);
            sh.wake.notify_all();
        }
    }

    /// Skips the pending stages whose upstream failed (with the reason),
    /// then takes, of the ready ones, the one heading the costliest chain.
    fn take_ready(&self, s: &mut Sched, prio: &HashMap<String, f64>) -> Option<String> {
        let blocked: Vec<(usize, String)> = s
            .pending
            .iter()
            .enumerate()
            .filter_map(|(i, n)| {
                let st = self.stage(n).ok()?;
                st.upstream()
                    .find(|u| s.failed.contains_key(*u))
                    .map(|u| (i, format!("skipped: upstream `{u}` failed")))
            })
            .collect();
        for (i, why) in blocked.into_iter().rev() {
            let n = s.pending.remove(i);
            s.failed.insert(n, why);
        }
        let ready = s
            .pending
            .iter()
            .enumerate()
            .filter(|(_, n)| {
                self.stage(n)
                    .map(|st| st.upstream().all(|u| s.done.contains_key(u)))
                    .unwrap_or(false)
            })
            .max_by(|(i, a), (j, b)| prio[*a].total_cmp(&prio[*b]).then(j.cmp(i)))
            .map(|(i, _)| i)?;
        Some(s.pending.remove(ready))
    }

    /// After the workers: the outcomes in run order, the summary, and (when
    /// every stage completed) the manifest and the exports.
    fn conclude(
        &self,
        order: &[String],
        s: Sched,
        opts: &RunOptions,
        log: &RunLog,
    ) -> Result<Vec<Outcome>> {
        let mut outcomes = s.outcomes;
        let pos: HashMap<&String, usize> = order.iter().enumerate().map(|(i, n)| (n, i)).collect();
        outcomes.sort_by_key(|o| pos[&o.stage]);
        if !opts.quiet {
            print_summary(&outcomes, &s.failed);
        }
        let ran = outcomes.iter().filter(|o| o.status == Status::Ran).count();
        let cached = outcomes
            .iter()
            .filter(|o| o.status == Status::Cached)
            .count();
        let end = serde_json::json!({"event": "end", "ran": ran, "cached": cached, "failed": s.failed.len()});
        if !s.failed.is_empty() {
            log.event(&end);
            let list: Vec<String> = s
                .failed
                .iter()
                .map(|(n, e)| format!("  {n}: {e}"))
                .collect();
            bail!(
                "{} stage(s) did not complete:\n{}",
                s.failed.len(),
                list.join("\n")
            );
        }
        // the manifest first, the end marker last: a run killed in between
        // leaves published files that `status` finds differing from the
        // manifest and the next run's export checks and replaces
        self.write_manifest(&outcomes)?;
        super::fault_point("@manifest");
        self.export(&outcomes)?;
        super::fault_point("@export");
        log.event(&end);
        Ok(outcomes)
    }
}
