# Integer-order ISD: the FO-ISD network with each fractional element replaced by its
# Oustaloup approximation (the paper's Eq. 7/8: 2 cells over [1e-3, 1e3] rad/s), i.e. the
# strut that can be built from ordinary resistors, capacitors and inductors.
# All values SI. YAML note: `1e-3` and `1.0e-3` are both numbers (YAML 1.2); a key given twice is refused.
name: IO-ISD
ms: 675.0          # sprung mass [kg], > 0
mu: 62.5           # unsprung mass [kg], > 0
kt: 290000.0       # tyre stiffness [N/m], > 0
k: 53100.0         # suspension spring stiffness [N/m], > 0
c: 1000.0          # suspension damping [N s/m], >= 0
inerter:
  b: 10.0          # ball-screw inertance [kg], >= 0
  lead: 0.010           # ball-screw lead [m/rev], > 0
  kt_motor: 0.133041347 # motor torque constant [N m/A], > 0 (kt_motor * ke_motor = 0.0177)
  ke_motor: 0.133041347 # motor back-EMF constant [V s/rad], = kt_motor within 5 % (a PM motor)
  Rm: 0.0          # motor winding resistance [ohm], >= 0
  network:
    elements:
      R1: 4.69     # [ohm]
      R2: 0.15     # [ohm]
      R3: 246.86   # [ohm]
      Ca: 0.08     # [F s^(a-1)]
      a: 0.82      # order [-], in (0, 2)
      Lb: 0.28     # [H s^(b-1)]
      b: 0.88      # order [-], in (0, 2)
    approximation:
      wb: 1.0e-3   # lower edge of the approximation band [rad/s], > 0
      wh: 1.0e+3   # upper edge [rad/s], > wb
      cells: 2     # Oustaloup cells per fractional element (2 = the paper's second order)
