//! Peaks as R's `pracma::findpeaks(x, nups, ndowns)` finds them, which
//! workloopR's `select_cycles` uses to split a work loop into cycles: the
//! signs of successive differences written as a string of `+`, `-` and `0`,
//! and every non-overlapping, leftmost-longest match of at least `nups` rises
//! followed by at least `ndowns` falls is one peak (a flat step, `0`, breaks
//! a run). The peak is the first maximum of `x` over the match.

/// One peak: indices into `x` (0-based), as pracma's columns 2–4 less one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunPeak {
    /// Where the maximum is.
    pub peak: usize,
    /// Where the run of rises starts (the trough before the peak).
    pub start: usize,
    /// Where the run of falls ends.
    pub end: usize,
}

/// The sign of one difference as pracma writes it.
fn sign(d: f64) -> u8 {
    if d > 0.0 {
        b'+'
    } else if d < 0.0 {
        b'-'
    } else {
        b'0'
    }
}

/// pracma's `findpeaks(x, nups = nups, ndowns = ndowns)` with its other
/// arguments at their defaults (no height, distance or threshold limits).
pub fn findpeaks(x: &[f64], nups: usize, ndowns: usize) -> Vec<RunPeak> {
    let s: Vec<u8> = x.windows(2).map(|w| sign(w[1] - w[0])).collect();
    let mut peaks = Vec::new();
    let mut i = 0;
    while i < s.len() {
        // a match `[+]{nups,}[-]{ndowns,}` starting at i: the regex is greedy,
        // so it takes every rise, then every fall
        let ups = s[i..].iter().take_while(|&&c| c == b'+').count();
        if ups == 0 || ups < nups.max(1) {
            i += ups.max(1);
            continue;
        }
        let downs = s[i + ups..].iter().take_while(|&&c| c == b'-').count();
        if downs < ndowns.max(1) {
            // no match starts inside these rises either (a later start has
            // fewer rises and the same falls)
            i += ups;
            continue;
        }
        // pracma: x1 = match start, x2 = x1 + length (1-based), so the match
        // covers x[x1 ..= x2]; 0-based that is i ..= i + ups + downs
        let (start, end) = (i, i + ups + downs);
        let mut peak = start;
        for k in start..=end {
            if x[k] > x[peak] {
                peak = k;
            }
        }
        peaks.push(RunPeak { peak, start, end });
        i = end;
    }
    peaks
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: pracma's regular expression over the sign string,
    /// matched leftmost-longest as R's `gregexpr` does.
    fn by_regex(x: &[f64], nups: usize, ndowns: usize) -> Vec<RunPeak> {
        let s: String = x.windows(2).map(|w| sign(w[1] - w[0]) as char).collect();
        let b = s.as_bytes();
        let mut out = Vec::new();
        let mut i = 0;
        'scan: while i < b.len() {
            // try the leftmost start: greedy rises, then greedy falls, with
            // backtracking over the number of rises (never needed: a shorter
            // run of rises is followed by a rise, not a fall)
            for ups in (nups.max(1)..=b.len() - i).rev() {
                if !b[i..i + ups].iter().all(|&c| c == b'+') {
                    continue;
                }
                let downs = b[i + ups..].iter().take_while(|&&c| c == b'-').count();
                if downs >= ndowns.max(1) {
                    let (start, end) = (i, i + ups + downs);
                    let seg = &x[start..=end];
                    let m = seg.iter().cloned().fold(f64::MIN, f64::max);
                    let peak = start + seg.iter().position(|&v| v == m).unwrap();
                    out.push(RunPeak { peak, start, end });
                    i = end;
                    continue 'scan;
                }
            }
            i += 1;
        }
        out
    }

    #[test]
    fn a_sine_has_one_peak_per_period_with_its_trough_and_fall() {
        let x: Vec<f64> = (0..400)
            .map(|i| (i as f64 * std::f64::consts::PI / 50.0).sin())
            .collect();
        let p = findpeaks(&x, 10, 10);
        assert_eq!(p.len(), 4);
        assert_eq!(p[0].peak, 25);
        // the first run of rises starts at the first sample; later ones at
        // the troughs (75, 175, ...), each ending at the next trough
        assert_eq!((p[0].start, p[1].start), (0, 75));
        assert_eq!(p[1].end, 175);
    }

    #[test]
    fn agrees_with_the_regular_expression_on_random_walks() {
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) % 5) as f64 - 2.0
        };
        for _ in 0..200 {
            let mut x = vec![0.0];
            for _ in 0..120 {
                let v = x[x.len() - 1] + next();
                x.push(v);
            }
            for (u, d) in [(1, 1), (2, 1), (3, 2), (1, 4)] {
                assert_eq!(findpeaks(&x, u, d), by_regex(&x, u, d), "{x:?} {u} {d}");
            }
        }
    }

    #[test]
    fn flat_steps_break_runs_and_nothing_matches_in_a_monotone_signal() {
        assert!(findpeaks(&[0.0, 1.0, 2.0, 3.0], 1, 1).is_empty());
        // + + 0 - - : the flat step breaks the run, so no peak
        assert!(findpeaks(&[0.0, 1.0, 2.0, 2.0, 1.0, 0.0], 1, 1).is_empty());
        assert_eq!(
            findpeaks(&[0.0, 1.0, 0.0], 1, 1),
            [RunPeak {
                peak: 1,
                start: 0,
                end: 2
            }]
        );
    }
}
