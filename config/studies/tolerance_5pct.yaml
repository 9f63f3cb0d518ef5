# Tolerance analysis: Monte Carlo over the components of the fractional-order network.
# Resistors +-5 % (uniform), Ca and Lb +-5 % and their orders +-2 % (normal, tol = 3 sigma),
# around Table 1. Which component dominates the variance of each index?
# Run: fosusp tolerance config/studies/tolerance_5pct.yaml
name: tolerance_5pct
description: ordinary resistors (+-5 %), 5 % reactive elements, 2 % orders
base: fo_isd
road:
  class: C                       # ISO 8608 road class
  speed: 20.0                    # [m/s]
samples: 2000                    # Monte Carlo draws
seed: 1                          # seed of the draws (same seed, same sample)
parameters:
  network.R1: {random: uniform, tol: 0.05}   # [ohm] 4.69 +- 5 %
  network.R2: {random: uniform, tol: 0.05}   # [ohm] 0.15 +- 5 %
  network.R3: {random: uniform, tol: 0.05}   # [ohm] 246.86 +- 5 %
  network.Ca: {random: normal, tol: 0.05}    # [F s^(a-1)] 0.08 +- 5 % (3 sigma)
  network.a: {random: normal, tol: 0.02}     # order [-] 0.82 +- 2 % (3 sigma)
  network.Lb: {random: normal, tol: 0.05}    # [H s^(b-1)] 0.28 +- 5 % (3 sigma)
  network.b: {random: normal, tol: 0.02}     # order [-] 0.88 +- 2 % (3 sigma)
objectives: [rms_exact]
