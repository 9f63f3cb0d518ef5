# Paper Section 3: fractional inductor Lb x its order b, the rest at Table 1
# (Lb = 0.28 H, b = 0.88). Admittance of the element: 1 / (Lb s^b). Numbers are SI.
name: lb_order
description: fractional inductor and its order (paper Section 3)
base: fo_isd
road:
  class: C                       # ISO 8608 road class
  speed: 20.0                    # [m/s]
parameters:
  network.Lb: {lo: 0.14, hi: 0.42, num: 33}   # inductance [H s^(b-1)]
  network.b: {lo: 0.1, hi: 0.9, num: 33}      # order b [-], in (0, 2)
objectives: [rms_exact]
