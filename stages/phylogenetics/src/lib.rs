//! springwing-phylogenetics: Newick trees, discrete-character Mk models,
//! ancestral-state reconstruction, node constraints, hidden-rates models and
//! stochastic character mapping, for the flight-muscle analysis of *Springs and
//! Wings* Ch. 4 / App. D.1.1 (and any Newick tree plus tip table).
//!
//! # Log-likelihood convention
//! Every `log_likelihood` reported by this crate uses the root prior of the fit;
//! with [`mk::RootPrior::Equal`] this is the *flat-root* convention of phytools'
//! `fitMk` (root states weighted 1/k). ape's `ace` weights each root state by 1,
//! i.e. reports `log_likelihood + ln k`; that value is given as
//! `log_likelihood_ape` in [`mk::MkFit`].
//!
//! Modules:
//! * [`tree`]: tree type with ape numbering, Newick reader/writer, queries;
//! * [`states`]: tip-state table reader and character coding;
//! * [`mk`]: rate models (ER/SYM/ARD/custom index), pruning likelihood, ML fit;
//! * [`asr`]: marginal (two-pass) and joint (Pupko) reconstruction;
//! * [`constraints`]: fixed-node refits and the §D.1.1 lineage procedure;
//! * [`hidden`]: corHMM-style hidden-rates (rate-class) models;
//! * [`claims`]: the qualitative claims of §4.2 tested on a run's results;
//! * [`compare`]: AIC model comparison;
//! * [`simmap`]: stochastic character mapping and analytic expected transitions;
//! * [`dissertation`]: the whole §4.2 / D.1.1 analysis in one call;
//! * [`run`]: one-call entry point for the CLI and a plain-text formatter.
#![allow(clippy::needless_range_loop)] // index loops read clearer in the numerical kernels

pub mod asr;
pub mod claims;
pub mod compare;
pub mod constraints;
pub mod dissertation;
pub mod hidden;
pub mod mk;
pub mod nexus;
pub mod run;
pub mod simmap;
pub mod states;
pub mod tree;

pub use tree::{NewickError, NodeId, Tree, TreeError, parse_newick};

/// Crate-wide error.
#[derive(Debug, thiserror::Error)]
pub enum PhyloError {
    #[error(transparent)]
    Newick(#[from] NewickError),
    #[error(transparent)]
    Tree(#[from] TreeError),
    #[error("tip-state table: {0}")]
    States(String),
    #[error("model: {0}")]
    Model(String),
    #[error("optimizer: {0}")]
    Optimizer(String),
}

pub type Result<T> = std::result::Result<T, PhyloError>;
