// Appendix D captions (the reconstruction's supplementary figures and tables).
#import "/lib/format.typ": num, printed, count, finding-sentence
#import "hawkmoth.typ": settings-note, grid-note, findings-sentences, robobee-note, transition-runs, verdicts
#import "tree.typ": tree-note

#let app-d = (
  "Table D.1": v => [Table D.1 as printed (nominal values, ± omitted) with values we derive from it. Eq. D.8 and D.10 reproduce $I$ and $Gamma$; $T = phi_0 \/ X_0$ with both amplitudes peak-to-peak gives #num(v.transmission_pp, sig: 4) rad m#super[−1], twice the printed #printed(v.transmission) (which matches half the stroke over $X_0$); the simulations use the printed #printed(v.transmission) and the rotational stiffness $k \/ T^2$ for $T_n$. The resting muscle length $L$ of Eq. D.7 is not listed; it is absorbed in the tuned asynchronous gain.],
  "Table D.2": v => [Table D.2 as printed ($k$ printed in N m; as a torsion spring it is N m rad#super[−1]; $T$ = 1) with the natural period and frequency derived from it (the text gives $T_n$ = 0.416 s).],
  "Table D.3": v => [Table D.3 as printed, with $k$ read as a linear stiffness in N m#super[−1] (printed "N m"; with $T$ in rad m#super[−1] it must be N m#super[−1]) and the derived natural period and frequency. The text does not say how the values were obtained.],
  "Figure D.6": v => [
    #robobee-note(v) Left: the whole run; right: the onset of the fully asynchronous phase. #transition-runs(v). #verdicts(v.findings)
  ],
  "Figure D.7": v => [
    Emergent frequency over $f_s$ of purely asynchronous ($K_r$ = 0) runs at #count(v.n_points) log-spaced $t_0 \/ T_n$ (points; runs whose amplitude stays below #printed(v.min_amplitude_deg)° are left out), and of the linearisation about rest (line). The thesis's linear analysis is in its SI; ours adapts the Ch3 Hopf analysis (Eq. 3.26–3.31) to Eq. 4.2 with the unit-area kernel of Eq. D.2 and the effective gain of the discrete filter (#num(v.effective_gain, sig: 3) N rad#super[−1]): oscillations grow above the critical $t_0 \/ T_n$ = #num(v.critical_t0_over_tn, sig: 3) (dashed; #num(v.critical_t0_over_tn_zero_gain, sig: 3) in the zero-gain limit), at #num(v.critical_frequency_hz, sig: 3) Hz there. The linear frequency equals $f_s$ at $t_0 \/ T_n$ = #if v.linear_bridge_t0_over_tn == none [— (not bracketed)] else [#num(v.linear_bridge_t0_over_tn, sig: 3)]. #findings-sentences(v.findings) #settings-note(v.settings)
  ],
  "Figure D.8a": v => [
    The last #printed(v.show_s) s of the wing angle at $K_r$ = #printed(v.k_r) and $t_0 \/ T_n$ = #v.t0.map(printed).join[, ] (our choice: the text does not give its three values), each trace shifted down by #printed(v.offset)°; dots mark the positive peaks (local maxima above the mean) used for the stroke-to-stroke amplitude variation, the standard deviation of peak-to-peak angles (in the legend). #settings-note(v.settings)
  ],
  "Figure D.8b": v => [
    Standard deviation of the peak-to-peak wing angles in the last #num(100 * v.settings.window, sig: 2) % of every run of the sweep (#grid-note(v.grid)); +: the three runs of panel (a). #finding-sentence(v.finding) #settings-note(v.settings)
  ],
  "Figure D.1": v => [The dated insect-order phylogeny with the coded muscle type of each tip. #tree-note(v.tree)],
  "Figure D.2": v => [Internal nodes labelled with ape's numbers (tips 1…n, root n + 1, preorder), so every number in the node table can be found on the tree and compared with R. #tree-note(v.tree)],
  "Figure D.3": v => [Marginal probabilities as pies at every internal node, with node numbers. #tree-note(v.tree)],
  "Table S2": v => [Marginal probabilities of each state at every internal node (#v.model model, flat root prior), nodes numbered as ape does. #tree-note(v.tree)],
  "Table S-IIA": v => [Every rate model (equal rates, symmetric, all rates different, and two-rate-class hidden-rates models) fitted to every coding of the tips, with AIC within each coding and the probability of asynchrony at the putative origin. The thesis reports that single-rate-class models all place a single origin there and that hidden-rates models overfit by AIC, but gives no AIC values.],
)
