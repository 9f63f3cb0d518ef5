# Traditional passive strut (spring ∥ damper, no inerter), fitted to the paper's passive bench
# results (docs/PHYSICS.md §12); same masses and tyre as the FO-ISD car. All values SI.
name: passive
ms: 675.0          # sprung mass [kg], > 0
mu: 62.5           # unsprung mass [kg], > 0
kt: 290000.0       # tyre stiffness [N/m], > 0
k: 49000.0         # suspension spring stiffness [N/m], > 0
c: 2900.0          # suspension damping [N s/m], >= 0
inerter: null      # no inerter
