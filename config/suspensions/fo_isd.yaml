# FO-ISD suspension: the paper's Table 1 (Shen et al., Sensors 2025, 25(14), 4255).
# Quarter car with a strut of spring ∥ damper ∥ mechatronic inerter; the inerter's motor is
# loaded by the fractional-order biquadratic network (Ca s^a ∥ R3) + (R1 ∥ (R2 + Lb s^b)).
# All values SI. Read by `fosusp simulate config/suspensions/fo_isd.yaml`.
# YAML note: `1e-3` and `1.0e-3` are both numbers (YAML 1.2); a key given twice is refused.
name: FO-ISD
ms: 675.0          # sprung mass [kg], > 0
mu: 62.5           # unsprung mass [kg], > 0
kt: 290000.0       # tyre stiffness [N/m], > 0
k: 53100.0         # suspension spring stiffness [N/m], > 0
c: 1000.0          # suspension damping [N s/m], >= 0
inerter:
  b: 10.0          # ball-screw inertance [kg], >= 0
  # Motor constant Ke = (2 pi / lead)^2 kt_motor ke_motor ~ 6.99e3 [N s m^-1 S^-1]
  # (reconstructed, docs/PHYSICS.md §2, §12). A permanent-magnet motor's kt [N m/A] and ke [V s/rad]
  # are one number in SI units: a pair differing by more than 5 % is refused. The forces depend on
  # the product alone (0.0177 here); give `Ke:` directly instead of these three if you know only it.
  lead: 0.010           # ball-screw lead [m/rev], > 0
  kt_motor: 0.133041347 # motor torque constant [N m/A], > 0 (sqrt(0.0177))
  ke_motor: 0.133041347 # motor back-EMF constant [V s/rad], = kt_motor within 5 %
  Rm: 0.0          # motor winding resistance [ohm], >= 0 (0 = negligible)
  network:
    elements:
      R1: 4.69     # [ohm], > 0
      R2: 0.15     # [ohm], > 0
      R3: 246.86   # [ohm], > 0
      Ca: 0.08     # fractional capacitor, admittance Ca s^a [F s^(a-1)], > 0
      a: 0.82      # its order [-], in (0, 2)
      Lb: 0.28     # fractional inductor, admittance 1/(Lb s^b) [H s^(b-1)], > 0
      b: 0.88      # its order [-], in (0, 2)
