//! The stage graph: dependency order, and which ready stage to start first.

use std::collections::HashMap;

use anyhow::{Result, bail};

use super::Project;

impl Project {
    /// `targets` and everything they depend on, in dependency order.
    pub fn topo_order(&self, targets: &[String]) -> Result<Vec<String>> {
        let mut order = Vec::new();
        let mut state: HashMap<&str, u8> = HashMap::new();
        fn visit<'a>(
            p: &'a Project,
            name: &'a str,
            state: &mut HashMap<&'a str, u8>,
            order: &mut Vec<String>,
            path: &mut Vec<&'a str>,
        ) -> Result<()> {
            match state.get(name) {
                Some(2) => return Ok(()),
                Some(1) => bail!("the stages form a cycle: {} → {name}", path.join(" → ")),
                _ => {}
            }
            state.insert(name, 1);
            path.push(name);
            let stage = p.stage(name)?;
            for up in stage.upstream() {
                visit(p, up, state, order, path)?;
            }
            path.pop();
            state.insert(name, 2);
            order.push(name.to_string());
            Ok(())
        }
        for t in targets {
            visit(self, t, &mut state, &mut order, &mut Vec::new())?;
        }
        Ok(order)
    }

    /// Each stage's priority: its own cost plus the costliest chain of stages
    /// below it (critical path), so the scheduler starts long chains first.
    /// A stage's cost is its last run's duration when the store has it, else
    /// one second.
    pub(super) fn priorities(&self, order: &[String]) -> HashMap<String, f64> {
        let mut below: HashMap<&str, Vec<&str>> = HashMap::new();
        for name in order {
            if let Ok(s) = self.stage(name) {
                for up in s.upstream() {
                    below.entry(up).or_default().push(name);
                }
            }
        }
        let mut prio: HashMap<String, f64> = HashMap::new();
        // reverse dependency order: every stage below is done first
        for name in order.iter().rev() {
            let own = self.last_seconds(name).unwrap_or(1.0);
            let chain = below
                .get(name.as_str())
                .into_iter()
                .flatten()
                .filter_map(|d| prio.get(*d))
                .fold(0.0_f64, |a, &b| a.max(b));
            prio.insert(name.clone(), own + chain);
        }
        prio
    }

    /// How long the stage's last run took, from its cached entry.
    fn last_seconds(&self, name: &str) -> Option<f64> {
        let key = self.last_parts(name)?.key();
        self.store.load(&key).map(|e| e.seconds)
    }
}
