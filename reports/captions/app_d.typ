// Appendix D captions (the reconstruction's supplementary figures and tables).
#import "/lib/format.typ": num
#import "tree.typ": tree-note

#let app-d = (
  "Figure D.1": v => [The dated insect-order phylogeny with the coded muscle type of each tip. #tree-note(v.tree)],
  "Figure D.2": v => [Internal nodes labelled with ape's numbers (tips 1…n, root n + 1, preorder), so every number in the node table can be found on the tree and compared with R. #tree-note(v.tree)],
  "Figure D.3": v => [Marginal probabilities as pies at every internal node, with node numbers. #tree-note(v.tree)],
  "Table S2": v => [Marginal probabilities of each state at every internal node (#v.model model, flat root prior), nodes numbered as ape does. #tree-note(v.tree)],
  "Table S-IIA": v => [Every rate model (equal rates, symmetric, all rates different, and two-rate-class hidden-rates models) fitted to every coding of the tips, with AIC within each coding and the probability of asynchrony at the putative origin. The thesis reports that single-rate-class models all place a single origin there and that hidden-rates models overfit by AIC, but gives no AIC values.],
)
