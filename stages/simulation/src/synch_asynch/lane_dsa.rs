//! The delayed-stretch-activation filter of every lane of a batch
//! ([`super::run`]), fed one velocity sample per lane and step: the exact
//! O(1) recursion of the truncated FIR in one ring for all lanes when they
//! share a tap count, the untruncated recursion, or one filter per lane.

use super::kernel::{AnyFilter, DirectFir, DsaFilter, FirKernel, RecursiveFir};
use super::model::DsaImpl;

/// The dSA filters of all lanes, fed one sample per lane and step: for
/// lane `c`, `z = filter.lane(c, u, old[c])` with `old = filter.old()` read
/// before the step's lane loop and `filter.advance(&u)` after it.
pub(super) trait LaneDsa<const B: usize> {
    /// The inputs leaving the truncated kernel at this step (0 if none).
    fn old(&self) -> [f64; B];
    fn lane(&mut self, c: usize, u: f64, old: f64) -> f64;
    fn advance(&mut self, u: &[f64; B]);
}

/// Truncated recursion (the same arithmetic as [`RecursiveFir::push`]) with
/// one tap count for every lane (the lanes of a sweep row share their
/// kernel): one ring of lane rows, one position.
pub(super) struct RecursiveLanes<const B: usize> {
    amp: [f64; B],
    q3: [f64; B],
    q4: [f64; B],
    q3m: [f64; B],
    q4m: [f64; B],
    s3: [f64; B],
    s4: [f64; B],
    delay: Vec<[f64; B]>,
    pos: usize,
}

impl<const B: usize> RecursiveLanes<B> {
    /// None unless every lane has the same tap count.
    fn new(firs: &[&FirKernel]) -> Option<Self> {
        let m = firs[0].len();
        if firs.iter().any(|f| f.len() != m) {
            return None;
        }
        let col =
            |g: &dyn Fn(&FirKernel) -> f64| -> [f64; B] { std::array::from_fn(|c| g(firs[c])) };
        Some(Self {
            amp: col(&|f| f.amp),
            q3: col(&|f| f.q3),
            q4: col(&|f| f.q4),
            // as RecursiveFir: q^M with M the tap count
            q3m: col(&|f| f.q3.powi(f.len() as i32)),
            q4m: col(&|f| f.q4.powi(f.len() as i32)),
            s3: [0.0; B],
            s4: [0.0; B],
            delay: vec![[0.0; B]; m.max(1)],
            pos: 0,
        })
    }
}

impl<const B: usize> LaneDsa<B> for RecursiveLanes<B> {
    #[inline(always)]
    fn old(&self) -> [f64; B] {
        self.delay[self.pos]
    }
    #[inline(always)]
    fn lane(&mut self, c: usize, u: f64, old: f64) -> f64 {
        self.s3[c] = self.q3[c] * self.s3[c] + u - self.q3m[c] * old;
        self.s4[c] = self.q4[c] * self.s4[c] + u - self.q4m[c] * old;
        self.amp[c] * (self.s4[c] - self.s3[c])
    }
    #[inline(always)]
    fn advance(&mut self, u: &[f64; B]) {
        self.delay[self.pos] = *u;
        self.pos += 1;
        if self.pos == self.delay.len() {
            self.pos = 0;
        }
    }
}

/// Untruncated recursion ([`RecursiveFir`] with `truncate = false`).
pub(super) struct UntruncatedLanes<const B: usize> {
    amp: [f64; B],
    q3: [f64; B],
    q4: [f64; B],
    s3: [f64; B],
    s4: [f64; B],
}

impl<const B: usize> LaneDsa<B> for UntruncatedLanes<B> {
    #[inline(always)]
    fn old(&self) -> [f64; B] {
        [0.0; B]
    }
    #[inline(always)]
    fn lane(&mut self, c: usize, u: f64, _old: f64) -> f64 {
        self.s3[c] = self.q3[c] * self.s3[c] + u;
        self.s4[c] = self.q4[c] * self.s4[c] + u;
        self.amp[c] * (self.s4[c] - self.s3[c])
    }
    #[inline(always)]
    fn advance(&mut self, _u: &[f64; B]) {
        // no delay line: nothing leaves the kernel
    }
}

/// One filter per lane (direct FIR, or truncated recursions of different
/// lengths).
pub(super) struct PerLane(Vec<AnyFilter>);

impl<const B: usize> LaneDsa<B> for PerLane {
    #[inline(always)]
    fn old(&self) -> [f64; B] {
        [0.0; B]
    }
    #[inline(always)]
    fn lane(&mut self, c: usize, u: f64, _old: f64) -> f64 {
        self.0[c].push(u)
    }
    #[inline(always)]
    fn advance(&mut self, _u: &[f64; B]) {
        // no delay line: nothing leaves the kernel
    }
}

/// The filter of every lane, by kind (each kind gets its own loop).
pub(super) enum Filters<const B: usize> {
    Recursive(RecursiveLanes<B>),
    Untruncated(UntruncatedLanes<B>),
    PerLane(PerLane),
}

impl<const B: usize> Filters<B> {
    pub(super) fn new(dsa: DsaImpl, firs: &[&FirKernel]) -> Self {
        let col =
            |g: &dyn Fn(&FirKernel) -> f64| -> [f64; B] { std::array::from_fn(|c| g(firs[c])) };
        match dsa {
            DsaImpl::Recursive => match RecursiveLanes::new(firs) {
                Some(r) => Filters::Recursive(r),
                None => Filters::PerLane(PerLane(
                    firs.iter()
                        .map(|f| AnyFilter::Recursive(RecursiveFir::new(f, true)))
                        .collect(),
                )),
            },
            DsaImpl::RecursiveUntruncated => Filters::Untruncated(UntruncatedLanes {
                amp: col(&|f| f.amp),
                q3: col(&|f| f.q3),
                q4: col(&|f| f.q4),
                s3: [0.0; B],
                s4: [0.0; B],
            }),
            DsaImpl::Fir => Filters::PerLane(PerLane(
                firs.iter()
                    .map(|f| AnyFilter::Direct(DirectFir::new(f)))
                    .collect(),
            )),
        }
    }
}
