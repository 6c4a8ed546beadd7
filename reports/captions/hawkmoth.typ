// What the captions of the simulated hawkmoth (Ch4, App D) say about the
// runs: their settings and tuned forces, and the K_r × t0/T_n grid.
#import "/lib/format.typ": num, printed, count, finding-sentence

#let settings-note(s) = [
  Runs: $Delta t$ = #printed(s.dt) s, #printed(s.duration) s, $phi(0)$ = #printed(s.phi0) rad, #s.method integration, FIR per §D.1.3 (#s.fir normalisation, #s.dsa.replace("_", " ") form, #s.velocity.replace("_", " ") velocity input), $f_s$ = #printed(s.freq_sync) Hz, $kappa$ = #printed(s.kappa). Forces tuned as in §D.1.4: $F_s$ = #num(s.f_sync, sig: 3) N gives #num(s.sync_pp)° at $K_r$ = 1 (thesis: 2.72 N, 117°); the asynchronous gain $mu F_a \/ (L T)$ = #num(s.async_gain, sig: 3) N rad#super[−1] gives #num(s.async_pp)° as the largest $K_r$ = 0 amplitude over #count(s.points) log-spaced $t_0 \/ T_n$ (where the thesis tuned is not stated).
]

#let grid-note(g) = [#count(g.n_kr) $K_r$ × #count(g.n_t0) $t_0 \/ T_n$ cells, $t_0 \/ T_n$ #num(g.t0_lo, sig: 2)–#num(g.t0_hi, sig: 2) on a log axis (the text gives the ranges, not the resolution)]

// The closing sentences on a figure's tested findings.
#let findings-sentences(fs) = for f in fs [#finding-sentence(f) ]

// The robobee transitions (Figs 4.3h–i, D.6): how the runs were made and
// judged, each run in numbers, and the verdicts.
#let robobee-note(v) = [Robobee wing: $K_r$ = 1 (synchronous at $f_s$), then $K_r$ linearly to 0, then fully asynchronous (dSA $r_3$ = 225 s#super[−1], $r_4$ = 135 s#super[−1]). Top: the $K_r$ schedule of each run. Each cycle's peak-to-peak amplitude (points, left axis) and its frequency from the spacing of the peaks, smoothed over #count(v.smoothing) cycles (line, right axis, with $f_s$ dashed; the thesis's smoothing is not stated). Wing angle from the displacement sensor via the linearised calibration and transmission. Smooth (our criterion; the thesis says it in words): every cycle of the ramp within ×#printed(v.band) of the synchronous amplitude and cycle-to-cycle changes of amplitude and frequency below #num(100 * v.smooth, sig: 1) % RMS; fluctuating: above #num(100 * v.fluctuating, sig: 2) %.]

#let transition-run(r) = if r.not_summarised != none [$f_s$ = #printed(r.f_s_hz) Hz: not summarised (#r.not_summarised)] else [$f_s$ = #printed(r.f_s_hz) Hz: synchronous #num(r.sync_pp_deg)° at #num(r.sync_f_hz) Hz, asynchronous #num(r.async_pp_deg)° at #num(r.async_f_hz) Hz; during the ramp amplitude #num(r.ramp_pp_min_ratio)–#num(r.ramp_pp_max_ratio) × synchronous, cycle-to-cycle change #num(100 * r.ramp_pp_fluctuation, sig: 2) % (amplitude) and #num(100 * r.ramp_f_fluctuation, sig: 2) % (frequency)]

#let transition-runs(v) = v.runs.map(transition-run).join[; ]

#let verdicts(fs) = for f in fs [#f.figure (#f.at("where")): #if f.holds [holds] else [does not hold]. ]
