# Paper Section 3 (Figs. 2-4): spring stiffness k x damping c, the rest at Table 1.
# 50 x 50 = 2,500 points, three RMS indices by exact PSD integration.
# Run: fosusp sweep config/studies/k_c_grid.yaml --plot   (results and figures next to this file)
# Numbers are SI; 1e-3 and 1.0e-3 are both numbers (YAML 1.2), and a key given twice is refused.
name: k_c_grid
description: spring stiffness x damping of the FO-ISD (paper Section 3)
base: fo_isd                     # preset (fo_isd, integer_isd, passive) or a suspension YAML
road:
  class: C                       # ISO 8608 road class A..H
  speed: 20.0                    # vehicle speed [m/s]
parameters:
  k: {lo: 12000.0, hi: 80000.0, num: 50}   # spring stiffness [N/m], linear grid
  c: {lo: 100.0, hi: 3000.0, num: 50}      # damping [N s/m], linear grid
objectives: [rms_exact]          # body acc [m/s^2], working space [m], tyre load [N] (RMS)
