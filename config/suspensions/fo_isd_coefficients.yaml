# FO-ISD suspension with its network given as the paper's printed coefficients: Table 1 of
# Shen et al., Sensors 2025, 25(14), 4255, lists A..H and the orders of the fractional
# biquadratic admittance (docs/PHYSICS.md §3.1, Eq. 9)
#   Ye(s) = (A s^(a+b) + B s^a + C s^b + D) / (E s^(a+b) + F s^a + G s^b + H)   [S]
# next to the element values of fo_isd.yaml. E is not printed; 1 is assumed (docs/PHYSICS.md
# §3.3, §12). The printed coefficients and elements differ by up to 0.62 dB and 3.3 deg over
# 0.01..100 Hz (networks.disagreement), so the indices differ from fo_isd.yaml's by up to 2 %.
# Everything else (masses, tyre, spring, damper, inertance, motor) is the preset fo_isd.
# Read by `fosusp simulate config/suspensions/fo_isd_coefficients.yaml`.
preset: fo_isd
name: FO-ISD (A..H)
inerter:
  network:
    coefficients:  # each in the unit that makes Ye an admittance [S], as printed
      A: 0.21      # numerator, s^(a+b)
      B: 3.70      # numerator, s^a
      C: 0.01      # numerator, s^b
      D: 0.20      # numerator, s^0
      E: 1.0       # denominator, s^(a+b) (not printed, assumed)
      F: 0.52      # denominator, s^a
      G: 2.88      # denominator, s^b
      H: 49.13     # denominator, s^0
      a: 0.82      # order [-], in (0, 2)
      b: 0.88      # order [-], in (0, 2)
