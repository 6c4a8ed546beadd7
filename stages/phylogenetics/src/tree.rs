//! Rooted trees with ape-compatible node numbering, and a Newick reader/writer.
//!
//! # Node numbering
//! Nodes are stored in a `Vec` whose index `i` corresponds to ape number `i + 1`:
//! tips are `0..n_tips` in order of appearance in the Newick text (ape 1..n), the
//! root is index `n_tips` (ape n+1), and the other internal nodes follow in preorder
//! (order of their opening parenthesis), exactly as `ape::read.tree` numbers them.
//!
//! # Polytomies, unary nodes, zero lengths
//! Multifurcations are supported directly by every algorithm of this crate (a
//! polytomy has the same likelihood as any resolution with zero-length branches).
//! Unary internal nodes (`((A:1):2)`) are accepted. Zero-length branches are allowed
//! (transition matrix = identity). Negative branch lengths are rejected by the
//! reader with an error carrying line and column.
//!
//! # Accepted Newick dialect
//! * optional tree name prefix `name = (...)` (ape style); `[comments]` anywhere
//!   between tokens; whitespace between tokens;
//! * unquoted labels (any characters except `()[]':;,` and whitespace), single-quoted
//!   labels with `''` as an escaped quote, and (leniently) double-quoted labels with
//!   `""` as an escaped quote;
//! * internal node labels (after `)`), branch lengths after `:` (root length kept as
//!   [`Tree::root_edge`]); the tree must end with `;`; only whitespace and comments
//!   may follow.
use serde::Serialize;
use std::collections::HashMap;
use std::fmt;

/// Index of a node in [`Tree::nodes`] (ape number minus one).
pub type NodeId = usize;

/// One node of a rooted tree.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Node {
    /// Label (tip name or internal label), if any.
    pub label: Option<String>,
    /// Length of the branch to the parent (`None` if absent in the Newick text).
    pub length: Option<f64>,
    pub parent: Option<NodeId>,
    pub children: Vec<NodeId>,
}

/// A rooted tree. See the module docs for the numbering.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tree {
    pub nodes: Vec<Node>,
    pub n_tips: usize,
    /// Tree name from a `name = ` prefix.
    pub name: Option<String>,
    /// Length given to the root, if any (ignored by the models, like ape's `root.edge`).
    pub root_edge: Option<f64>,
}

/// Error from reading Newick text; `line` and `column` are 1-based (column counts chars).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("Newick error at line {line}, column {column}: {message}")]
pub struct NewickError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}

/// Errors of tree queries.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TreeError {
    #[error("tip {0:?} is not in the tree")]
    UnknownTip(String),
    #[error("tip label {0:?} occurs more than once in the tree")]
    DuplicateTip(String),
    #[error("node number {0} is not in the tree (it has {1} nodes)")]
    UnknownNode(usize, usize),
    #[error("empty tip set")]
    EmptyTipSet,
    #[error("branch above node {0} has no length; a tree with branch lengths is needed")]
    MissingLength(usize),
}

// ---------------------------------------------------------------------------
// Parser

struct Parser<'a> {
    chars: Vec<char>,
    pos: usize,
    _src: &'a str,
}

#[derive(Debug)]
struct RawNode {
    label: Option<String>,
    length: Option<f64>,
    children: Vec<RawNode>,
}

// Iterative drop: a deeply nested tree must not overflow the stack.
impl Drop for RawNode {
    fn drop(&mut self) {
        let mut st = std::mem::take(&mut self.children);
        while let Some(mut n) = st.pop() {
            st.append(&mut n.children);
        }
    }
}

const MAX_DEPTH: usize = 1_000_000;

impl<'a> Parser<'a> {
    fn new(src: &'a str) -> Self {
        Parser {
            chars: src.chars().collect(),
            pos: 0,
            _src: src,
        }
    }

    fn err_at(&self, pos: usize, msg: impl Into<String>) -> NewickError {
        let mut line = 1;
        let mut col = 1;
        for &c in self.chars.iter().take(pos) {
            if c == '\n' {
                line += 1;
                col = 1;
            } else {
                col += 1;
            }
        }
        NewickError {
            line,
            column: col,
            message: msg.into(),
        }
    }

    fn err(&self, msg: impl Into<String>) -> NewickError {
        self.err_at(self.pos, msg)
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.pos).copied()
    }

    /// Skip whitespace and [comments].
    fn skip_ws(&mut self) -> Result<(), NewickError> {
        loop {
            match self.peek() {
                Some(c) if c.is_whitespace() => self.pos += 1,
                Some('[') => {
                    let start = self.pos;
                    self.pos += 1;
                    loop {
                        match self.peek() {
                            None => return Err(self.err_at(start, "unterminated [comment]")),
                            Some(']') => {
                                self.pos += 1;
                                break;
                            }
                            Some(_) => self.pos += 1,
                        }
                    }
                }
                _ => return Ok(()),
            }
        }
    }

    fn is_delim(c: char) -> bool {
        matches!(c, '(' | ')' | '[' | ']' | '\'' | '"' | ':' | ';' | ',') || c.is_whitespace()
    }

    fn quoted(&mut self, q: char) -> Result<String, NewickError> {
        let start = self.pos;
        self.pos += 1;
        let mut s = String::new();
        loop {
            match self.peek() {
                None => {
                    return Err(self.err_at(start, format!("unterminated {q}quoted{q} label")));
                }
                Some(c) if c == q => {
                    if self.chars.get(self.pos + 1) == Some(&q) {
                        s.push(q);
                        self.pos += 2;
                    } else {
                        self.pos += 1;
                        return Ok(s);
                    }
                }
                Some(c) => {
                    s.push(c);
                    self.pos += 1;
                }
            }
        }
    }

    fn label(&mut self) -> Result<Option<String>, NewickError> {
        self.skip_ws()?;
        match self.peek() {
            Some(q @ ('\'' | '"')) => Ok(Some(self.quoted(q)?)),
            Some(c) if !Self::is_delim(c) => {
                let mut s = String::new();
                while let Some(c) = self.peek() {
                    if Self::is_delim(c) {
                        break;
                    }
                    s.push(c);
                    self.pos += 1;
                }
                Ok(Some(s))
            }
            _ => Ok(None),
        }
    }

    fn length(&mut self) -> Result<Option<f64>, NewickError> {
        self.skip_ws()?;
        if self.peek() != Some(':') {
            return Ok(None);
        }
        self.pos += 1;
        self.skip_ws()?;
        let start = self.pos;
        let mut s = String::new();
        while let Some(c) = self.peek() {
            if Self::is_delim(c) {
                break;
            }
            s.push(c);
            self.pos += 1;
        }
        if s.is_empty() {
            return Err(self.err_at(start, "expected a branch length after ':'"));
        }
        let v: f64 = s
            .parse()
            .map_err(|_| self.err_at(start, format!("invalid branch length {s:?}")))?;
        if !v.is_finite() {
            return Err(self.err_at(start, format!("branch length {s:?} is not finite")));
        }
        if v < 0.0 {
            return Err(self.err_at(start, format!("negative branch length {s}")));
        }
        Ok(Some(v))
    }

    /// Parse a subtree iteratively (no recursion, so deep trees cannot overflow the stack).
    fn subtree(&mut self) -> Result<RawNode, NewickError> {
        // stack of partially built internal nodes
        let mut stack: Vec<RawNode> = Vec::new();
        loop {
            self.skip_ws()?;
            if self.peek() == Some('(') {
                if stack.len() >= MAX_DEPTH {
                    return Err(self.err("tree nested too deeply"));
                }
                self.pos += 1;
                stack.push(RawNode {
                    label: None,
                    length: None,
                    children: Vec::new(),
                });
                continue;
            }
            // a leaf (possibly with empty label)
            let label = self.label()?;
            let length = self.length()?;
            let mut done = RawNode {
                label,
                length,
                children: Vec::new(),
            };
            // close as many groups as possible
            loop {
                self.skip_ws()?;
                let Some(top) = stack.last_mut() else {
                    return Ok(done);
                };
                match self.peek() {
                    Some(',') => {
                        self.pos += 1;
                        top.children.push(done);
                        break;
                    }
                    Some(')') => {
                        self.pos += 1;
                        top.children.push(done);
                        let mut node = stack.pop().expect("non-empty");
                        node.label = self.label()?;
                        node.length = self.length()?;
                        done = node;
                    }
                    Some(c) => {
                        return Err(self.err(format!("unexpected {c:?}; expected ',' or ')'")));
                    }
                    None => return Err(self.err("unexpected end of input; expected ',' or ')'")),
                }
            }
        }
    }

    fn tree(&mut self) -> Result<(Option<String>, RawNode), NewickError> {
        self.skip_ws()?;
        // optional "name =" prefix: text before the first '(' that contains '='
        let mut name = None;
        if self.peek() != Some('(') {
            let rest: String = self.chars[self.pos..].iter().collect();
            let cut = rest.find(['(', ';']).unwrap_or(rest.len());
            if let Some(eq) = rest[..cut].find('=')
                && rest[eq + 1..].trim_start().starts_with('(')
                && !rest[..eq].contains(['\'', '"'])
            {
                let mut n = rest[..eq].trim();
                for q in ['\'', '"'] {
                    if n.len() >= 2 && n.starts_with(q) && n.ends_with(q) {
                        n = &n[1..n.len() - 1];
                    }
                }
                name = (!n.is_empty()).then(|| n.to_string());
                self.pos += rest[..eq + 1].chars().count();
            }
        }
        let root = self.subtree()?;
        self.skip_ws()?;
        match self.peek() {
            Some(';') => self.pos += 1,
            Some(c) => return Err(self.err(format!("unexpected {c:?}; expected ';'"))),
            None => return Err(self.err("missing ';' at end of tree")),
        }
        self.skip_ws()?;
        if let Some(c) = self.peek() {
            return Err(self.err(format!(
                "unexpected {c:?} after the end of the tree (only one tree is read)"
            )));
        }
        Ok((name, root))
    }
}

/// Parse one Newick tree (see the module docs for the dialect).
pub fn parse_newick(text: &str) -> Result<Tree, NewickError> {
    let mut p = Parser::new(text);
    let (name, raw) = p.tree()?;
    Ok(Tree::from_raw(name, raw))
}

impl Tree {
    fn from_raw(name: Option<String>, raw: RawNode) -> Tree {
        // First pass (preorder, iterative): count tips and internal nodes.
        let mut n_tips = 0usize;
        let mut stack = vec![&raw];
        while let Some(n) = stack.pop() {
            if n.children.is_empty() {
                n_tips += 1;
            }
            for c in n.children.iter().rev() {
                stack.push(c);
            }
        }
        let mut nodes: Vec<Node> = Vec::new();
        let mut tip_next = 0usize;
        let mut int_next = n_tips;
        let total = {
            let mut t = 0;
            let mut st = vec![&raw];
            while let Some(n) = st.pop() {
                t += 1;
                st.extend(n.children.iter());
            }
            t
        };
        nodes.resize(
            total,
            Node {
                label: None,
                length: None,
                parent: None,
                children: Vec::new(),
            },
        );
        // preorder with (node, parent id); children pushed reversed so visited left to right
        let mut st: Vec<(&RawNode, Option<NodeId>)> = vec![(&raw, None)];
        let mut root_edge = None;
        while let Some((n, parent)) = st.pop() {
            let id = if n.children.is_empty() {
                tip_next += 1;
                tip_next - 1
            } else {
                int_next += 1;
                int_next - 1
            };
            nodes[id].label = n.label.clone();
            nodes[id].parent = parent;
            if let Some(p) = parent {
                nodes[id].length = n.length;
                nodes[p].children.push(id);
            } else {
                root_edge = n.length;
            }
            for c in n.children.iter().rev() {
                st.push((c, Some(id)));
            }
        }
        // children were pushed in visiting order; visiting order is left-to-right
        let root_is_tip = raw.children.is_empty();
        let mut t = Tree {
            nodes,
            n_tips,
            name,
            root_edge,
        };
        if root_is_tip {
            // single-tip tree: the tip is also the root
            t.nodes.truncate(1);
        }
        t
    }

    /// Root node id (ape number `n_tips + 1`; for a one-tip tree, the tip).
    pub fn root(&self) -> NodeId {
        if self.nodes.len() == 1 {
            0
        } else {
            self.n_tips
        }
    }

    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    pub fn n_internal(&self) -> usize {
        self.nodes.len() - self.n_tips.min(self.nodes.len())
    }

    pub fn is_tip(&self, id: NodeId) -> bool {
        self.nodes[id].children.is_empty()
    }

    /// ape number of a node.
    pub fn ape_number(&self, id: NodeId) -> usize {
        id + 1
    }

    /// Node from an ape number.
    pub fn node_from_ape(&self, ape: usize) -> Result<NodeId, TreeError> {
        if ape == 0 || ape > self.nodes.len() {
            Err(TreeError::UnknownNode(ape, self.nodes.len()))
        } else {
            Ok(ape - 1)
        }
    }

    /// Tip labels in ape order (empty string for unlabelled tips).
    pub fn tip_labels(&self) -> Vec<String> {
        (0..self.n_tips)
            .map(|i| self.nodes[i].label.clone().unwrap_or_default())
            .collect()
    }

    /// Map from tip label to id; errors on duplicated labels.
    pub fn tip_index(&self) -> Result<HashMap<String, NodeId>, TreeError> {
        let mut m = HashMap::new();
        for i in 0..self.n_tips {
            let l = self.nodes[i].label.clone().unwrap_or_default();
            if m.insert(l.clone(), i).is_some() {
                return Err(TreeError::DuplicateTip(l));
            }
        }
        Ok(m)
    }

    /// Id of the tip with this label.
    pub fn tip(&self, label: &str) -> Result<NodeId, TreeError> {
        (0..self.n_tips)
            .find(|&i| self.nodes[i].label.as_deref() == Some(label))
            .ok_or_else(|| TreeError::UnknownTip(label.to_string()))
    }

    /// Internal nodes in preorder (root first), i.e. ids `n_tips..n_nodes` in order.
    pub fn internal_nodes(&self) -> Vec<NodeId> {
        (self.n_tips..self.nodes.len()).collect()
    }

    /// All nodes in preorder (parents before children).
    pub fn preorder(&self) -> Vec<NodeId> {
        let mut out = Vec::with_capacity(self.nodes.len());
        let mut st = vec![self.root()];
        while let Some(v) = st.pop() {
            out.push(v);
            for &c in self.nodes[v].children.iter().rev() {
                st.push(c);
            }
        }
        out
    }

    /// All nodes in postorder (children before parents).
    pub fn postorder(&self) -> Vec<NodeId> {
        let mut v = self.preorder();
        v.reverse();
        v
    }

    /// Sorted labels of the tips below (or at) a node.
    pub fn tips_below(&self, id: NodeId) -> Vec<String> {
        let mut out = Vec::new();
        let mut st = vec![id];
        while let Some(v) = st.pop() {
            if self.is_tip(v) {
                out.push(self.nodes[v].label.clone().unwrap_or_default());
            }
            st.extend(self.nodes[v].children.iter().copied());
        }
        out.sort();
        out
    }

    /// [`Tree::tips_below`] of every node, indexed by node id, in one
    /// postorder pass: each node merges its children's sorted lists, so the
    /// work is the size of the answer (linear for a deep chain of
    /// single-child nodes, where one walk per node would be quadratic).
    pub fn clades(&self) -> Vec<Vec<String>> {
        let mut clades: Vec<Vec<String>> = vec![Vec::new(); self.nodes.len()];
        for v in self.postorder() {
            let children = &self.nodes[v].children;
            clades[v] = if children.is_empty() {
                vec![self.nodes[v].label.clone().unwrap_or_default()]
            } else {
                let mut tips: Vec<String> = children
                    .iter()
                    .flat_map(|c| clades[*c].iter().cloned())
                    .collect();
                tips.sort();
                tips
            };
        }
        clades
    }

    /// Path from a node up to the root, both included.
    pub fn path_to_root(&self, id: NodeId) -> Vec<NodeId> {
        let mut out = vec![id];
        let mut v = id;
        while let Some(p) = self.nodes[v].parent {
            out.push(p);
            v = p;
        }
        out
    }

    /// Most recent common ancestor of a set of tips given by label.
    pub fn mrca<S: AsRef<str>>(&self, tips: &[S]) -> Result<NodeId, TreeError> {
        let ids = tips
            .iter()
            .map(|t| self.tip(t.as_ref()))
            .collect::<Result<Vec<_>, _>>()?;
        self.mrca_ids(&ids)
    }

    /// Most recent common ancestor of a set of node ids.
    pub fn mrca_ids(&self, ids: &[NodeId]) -> Result<NodeId, TreeError> {
        let Some(&first) = ids.first() else {
            return Err(TreeError::EmptyTipSet);
        };
        let mut path = self.path_to_root(first);
        for &id in &ids[1..] {
            let other: std::collections::HashSet<NodeId> =
                self.path_to_root(id).into_iter().collect();
            let keep = path.iter().position(|v| other.contains(v)).unwrap_or(0);
            path.drain(..keep);
        }
        Ok(path[0])
    }

    /// Branch length above a node, or an error if missing (the root has length 0).
    pub fn length(&self, id: NodeId) -> Result<f64, TreeError> {
        if self.nodes[id].parent.is_none() {
            return Ok(0.0);
        }
        self.nodes[id]
            .length
            .ok_or(TreeError::MissingLength(id + 1))
    }

    /// Check that every non-root branch has a length.
    pub fn require_lengths(&self) -> Result<(), TreeError> {
        for i in 0..self.nodes.len() {
            self.length(i)?;
        }
        Ok(())
    }

    /// Distance from the root to each node (missing lengths count as 0).
    pub fn depths(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.nodes.len()];
        for v in self.preorder() {
            if let Some(p) = self.nodes[v].parent {
                d[v] = d[p] + self.nodes[v].length.unwrap_or(0.0);
            }
        }
        d
    }

    /// Largest root-to-tip distance.
    pub fn height(&self) -> f64 {
        self.depths().into_iter().fold(0.0, f64::max)
    }

    /// Sum of branch lengths.
    pub fn total_length(&self) -> f64 {
        self.nodes
            .iter()
            .filter(|n| n.parent.is_some())
            .filter_map(|n| n.length)
            .sum()
    }

    /// True if every internal node has exactly two children.
    pub fn is_binary(&self) -> bool {
        (self.n_tips..self.nodes.len()).all(|i| self.nodes[i].children.len() == 2)
    }

    /// Write the tree as Newick (labels quoted with single quotes when needed,
    /// branch lengths in shortest round-trip form).
    pub fn to_newick(&self) -> String {
        self.to_newick_with(&|_| None)
    }

    /// [`Tree::to_newick`] with a comment after each node's label, e.g. the
    /// `[&p_async=0.38]` annotations FigTree and treeio read.
    pub fn to_newick_with(&self, note: &dyn Fn(NodeId) -> Option<String>) -> String {
        let mut s = String::new();
        if let Some(n) = &self.name {
            // names that could not be read back unambiguously are not written
            // (and a one-tip tree cannot carry a name prefix)
            if self.nodes.len() > 1
                && !n.trim().is_empty()
                && !n.chars().any(|c| "()[];=,'\"".contains(c))
            {
                s.push_str(n.trim());
                s.push_str(" = ");
            }
        }
        // iterative writer: (node, state) where state 0 = open, k = after child k
        enum Step {
            Enter(NodeId),
            Sep,
            Close(NodeId),
        }
        let mut st = vec![Step::Enter(self.root())];
        while let Some(step) = st.pop() {
            match step {
                Step::Enter(v) => {
                    let ch = &self.nodes[v].children;
                    if ch.is_empty() {
                        self.write_label_len(v, note(v), &mut s);
                    } else {
                        s.push('(');
                        st.push(Step::Close(v));
                        for (i, &c) in ch.iter().enumerate().rev() {
                            st.push(Step::Enter(c));
                            if i > 0 {
                                st.push(Step::Sep);
                            }
                        }
                    }
                }
                Step::Sep => s.push(','),
                Step::Close(v) => {
                    s.push(')');
                    self.write_label_len(v, note(v), &mut s);
                }
            }
        }
        s.push(';');
        s
    }

    fn write_label_len(&self, v: NodeId, note: Option<String>, s: &mut String) {
        if let Some(l) = &self.nodes[v].label {
            s.push_str(&quote_label(l));
        }
        if let Some(n) = note {
            s.push('[');
            s.push_str(&n);
            s.push(']');
        }
        let len = if self.nodes[v].parent.is_none() {
            self.root_edge
        } else {
            self.nodes[v].length
        };
        if let Some(b) = len {
            s.push(':');
            s.push_str(&format!("{b:?}"));
        }
    }
}

/// Quote a label for Newick if it is empty or contains delimiters or quotes.
pub fn quote_label(l: &str) -> String {
    if !l.is_empty() && !l.chars().any(Parser::is_delim) && !l.contains('=') {
        l.to_string()
    } else {
        format!("'{}'", l.replace('\'', "''"))
    }
}

impl fmt::Display for Tree {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_newick())
    }
}

/// A random rooted binary tree with `n_tips` tips (`t1`, `t2`, ...), built by
/// joining random pairs of lineages with exponential branch lengths (mean 1);
/// deterministic for a seed. For tests and benchmarks.
pub fn random_tree(n_tips: usize, seed: u64) -> Tree {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let n = n_tips.max(1);
    let mut pool: Vec<RawNode> = (0..n)
        .map(|i| RawNode {
            label: Some(format!("t{}", i + 1)),
            length: None,
            children: Vec::new(),
        })
        .collect();
    while pool.len() > 1 {
        let i = rng.random_range(0..pool.len());
        let mut a = pool.swap_remove(i);
        let j = rng.random_range(0..pool.len());
        let mut b = pool.swap_remove(j);
        a.length = Some(-(1.0 - rng.random::<f64>()).ln());
        b.length = Some(-(1.0 - rng.random::<f64>()).ln());
        pool.push(RawNode {
            label: None,
            length: None,
            children: vec![a, b],
        });
    }
    let root = pool.pop().expect("one node");
    Tree::from_raw(None, root)
}
