// What a reconstruction's caption says about the tree it ran on.
#let tree-note(tree) = if tree.stand_in [
  The tree is the order-level Misof et al. (2014) phylogeny with median ages; the thesis used the species-level recalibration of Tong et al. (2015), which is not available here, so node numbers and ages differ from the thesis's (its Node 200 is our crown of Thysanoptera + Hemiptera + Psocodea + Holometabola).
] else [
  The tree is #raw(tree.file).
]
