//! Tip-state tables and character coding.
//!
//! The table is CSV with a header containing at least `tip` and `state`
//! (further columns such as `source` and `note` are kept as text). State cells:
//! * a state label (`sync`, `async`, `wingless`, ...), trimmed;
//! * `?`, `unknown`, `NA` or an empty cell: unknown (all states equally likely);
//! * `a|b`: ambiguous between the listed states (tip likelihood 1 for each).
//!
//! Tips of the tree missing from the table are unknown. A tip in the table but not
//! in the tree, a tip listed twice, or a state label outside the declared state
//! list is an error.
use crate::tree::Tree;
use crate::{PhyloError, Result};
use serde::Serialize;
use std::collections::{BTreeSet, HashMap};

/// One row of the tip-state table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TipStateRow {
    pub tip: String,
    /// Raw state cell.
    pub state: String,
    pub source: String,
    pub note: String,
}

/// A parsed tip-state table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TipStateTable {
    pub rows: Vec<TipStateRow>,
}

/// What a state cell means.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub enum StateCell {
    Unknown,
    /// One or more (ambiguous) labels.
    States(Vec<String>),
}

/// Parse a state cell.
pub fn parse_state_cell(cell: &str) -> StateCell {
    let c = cell.trim();
    if c.is_empty() || c == "?" || c.eq_ignore_ascii_case("unknown") || c == "NA" {
        return StateCell::Unknown;
    }
    let mut v: Vec<String> = c
        .split('|')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    v.dedup();
    if v.is_empty() {
        StateCell::Unknown
    } else {
        StateCell::States(v)
    }
}

/// Where a quoted field opens that never closes (1-based line and column):
/// the CSV reader would otherwise take the rest of the file as its value.
fn unterminated_quote(text: &str) -> Option<(usize, usize)> {
    let (mut line, mut col) = (1, 0);
    let mut field_start = true;
    let mut open: Option<(usize, usize)> = None;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        col += 1;
        match (open.is_some(), c) {
            (false, '"') if field_start => open = Some((line, col)),
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                col += 1;
            }
            (true, '"') => open = None,
            _ => {}
        }
        if c == '\n' {
            line += 1;
            col = 0;
        }
        field_start = open.is_none() && (c == ',' || c == '\n');
    }
    open
}

/// Read a tip-state CSV table (see module docs).
pub fn read_tip_states(csv_text: &str) -> Result<TipStateTable> {
    if let Some((line, column)) = unterminated_quote(csv_text) {
        return Err(PhyloError::States(format!(
            "line {line}, column {column}: a quoted field opens here and is never closed"
        )));
    }
    let mut rdr = csv::ReaderBuilder::new()
        .flexible(false)
        .trim(csv::Trim::Headers)
        .from_reader(csv_text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| PhyloError::States(format!("cannot read header: {e}")))?
        .clone();
    let col = |name: &str| headers.iter().position(|h| h.eq_ignore_ascii_case(name));
    let tip_c = col("tip").ok_or_else(|| PhyloError::States("no `tip` column".into()))?;
    let state_c = col("state").ok_or_else(|| PhyloError::States("no `state` column".into()))?;
    let source_c = col("source");
    let note_c = col("note");
    let mut rows = Vec::new();
    let mut seen = HashMap::new();
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| PhyloError::States(format!("row {}: {e}", i + 2)))?;
        let get = |c: Option<usize>| c.and_then(|c| rec.get(c)).unwrap_or("").to_string();
        let tip = get(Some(tip_c)).trim().to_string();
        if tip.is_empty() {
            return Err(PhyloError::States(format!("row {}: empty tip name", i + 2)));
        }
        if let Some(prev) = seen.insert(tip.clone(), i + 2) {
            return Err(PhyloError::States(format!(
                "tip {tip:?} is listed twice (rows {prev} and {})",
                i + 2
            )));
        }
        rows.push(TipStateRow {
            tip,
            state: get(Some(state_c)).trim().to_string(),
            source: get(source_c),
            note: get(note_c),
        });
    }
    Ok(TipStateTable { rows })
}

/// Tip data coded for a model: `tip_liks[tip_id]` has one entry per state
/// (1 = compatible with the observation, 0 = not).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CharacterData {
    /// State labels, in model order.
    pub states: Vec<String>,
    /// One vector of length `states.len()` per tip, in ape tip order.
    pub tip_liks: Vec<Vec<f64>>,
    /// Tips with no information (missing from the table or coded unknown).
    pub unknown_tips: Vec<String>,
    /// Tips coded ambiguous between several (not all) states.
    pub ambiguous_tips: Vec<String>,
}

impl CharacterData {
    pub fn k(&self) -> usize {
        self.states.len()
    }

    /// Index of a state label.
    pub fn state_index(&self, label: &str) -> Result<usize> {
        self.states.iter().position(|s| s == label).ok_or_else(|| {
            PhyloError::States(format!(
                "unknown state label {label:?} (states: {})",
                self.states.join(", ")
            ))
        })
    }
}

/// Code a table for a tree. `state_order` fixes the state list and its order;
/// without it the states are the labels used in the table, sorted (as R's factor
/// levels, so the order matches ape).
pub fn code_tips(
    tree: &Tree,
    table: &TipStateTable,
    state_order: Option<&[String]>,
) -> Result<CharacterData> {
    let index = tree.tip_index()?;
    let cells: Vec<(usize, StateCell)> = table
        .rows
        .iter()
        .map(|r| {
            index
                .get(&r.tip)
                .map(|&id| (id, parse_state_cell(&r.state)))
                .ok_or_else(|| {
                    PhyloError::States(format!("tip {:?} of the table is not in the tree", r.tip))
                })
        })
        .collect::<Result<_>>()?;
    let states: Vec<String> = match state_order {
        Some(o) => {
            let set: BTreeSet<&String> = o.iter().collect();
            if set.len() != o.len() {
                return Err(PhyloError::States("state list has duplicates".into()));
            }
            o.to_vec()
        }
        None => {
            let mut set = BTreeSet::new();
            for (_, c) in &cells {
                if let StateCell::States(v) = c {
                    set.extend(v.iter().cloned());
                }
            }
            set.into_iter().collect()
        }
    };
    let k = states.len();
    if k < 2 {
        return Err(PhyloError::States(format!(
            "need at least two states, found {k} ({})",
            states.join(", ")
        )));
    }
    let mut tip_liks = vec![vec![1.0; k]; tree.n_tips];
    let mut coded = vec![false; tree.n_tips];
    let mut ambiguous = Vec::new();
    for (id, c) in &cells {
        if let StateCell::States(v) = c {
            let mut lik = vec![0.0; k];
            for s in v {
                let j = states.iter().position(|x| x == s).ok_or_else(|| {
                    PhyloError::States(format!(
                        "tip {:?}: unknown state label {s:?} (states: {})",
                        tree.nodes[*id].label.as_deref().unwrap_or(""),
                        states.join(", ")
                    ))
                })?;
                lik[j] = 1.0;
            }
            if v.len() < k {
                coded[*id] = true;
                if v.len() > 1 {
                    ambiguous.push(tree.nodes[*id].label.clone().unwrap_or_default());
                }
            }
            tip_liks[*id] = lik;
        }
    }
    let unknown_tips = (0..tree.n_tips)
        .filter(|&i| !coded[i])
        .map(|i| tree.nodes[i].label.clone().unwrap_or_default())
        .collect();
    Ok(CharacterData {
        states,
        tip_liks,
        unknown_tips,
        ambiguous_tips: ambiguous,
    })
}
