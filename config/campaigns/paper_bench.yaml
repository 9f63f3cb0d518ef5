# The paper's bench campaign: passive strut vs integer-order ISD on an ISO 8608 Class C road at
# 10, 20 and 30 m/s (Table 8), two repetitions (road seeds 1 and 2), and the speed bump of the
# paper (0.05 m high, 0.3 m long, 1 - cos, at 10 m/s) for the peak-to-peak values. Durations are
# kept modest so the whole campaign runs in about three minutes on 2 cores in lockstep.
name: paper_bench
reference: passive            # improvements [%] are against this suspension
on_failure: continue          # continue | stop: what a failed run (fault, e-stop, watchdog) does
suspensions:                  # name -> preset:NAME or a suspension YAML; a relative path is read from this file's folder
  passive: ../suspensions/passive.yaml
  integer_isd: ../suspensions/integer_isd.yaml
roads:                        # name -> road; each is a dimension value of the run matrix
  class_c:
    type: iso8608
    class: C
    duration: 8.0             # run length, ramps included [s]
    seed: 1                   # road seed of repetition 0; repetition r uses seed + r
  bump:
    type: bump
    height: 0.05              # [m]
    length: 0.3               # along the road [m]
    lead_in: 2.0              # flat road before the bump [s]
    duration: 5.0             # run length, ramps included [s]
    speeds: [10.0]            # this road only at these speeds [m/s]
band_limit: 15.0              # the servo plays the road low-passed [Hz]
speeds: [10.0, 20.0, 30.0]    # vehicle speeds [m/s]
repetitions: 2
bench:
  nodes:
    sim_rig:
      circuit_timeout: 2.0    # lockstep on shared cores: wall time a circuit state may take [s]
    actuator:
      limits:
        velocity: 2.0         # largest |velocity| [m/s]
