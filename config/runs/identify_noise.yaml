# Identification run: 60 s of band-limited random excitation for `fosusp identify`.
# The road is an ISO 8608 Class C profile at 20 m/s: its displacement PSD falls as f^-2, so its
# velocity spectrum is flat (white) over the band, which excites the strut evenly from the body
# mode to wheel hop. Low-passed at 25 Hz (zero-phase Butterworth) so the servo follows it.
# Within the actuator limits of config/bench_sim.yaml (stroke 0.1 m, 1.2 m/s, 150 m/s^2):
# largest |z| 0.056 m, |dz/dt| 0.80 m/s, |d2z/dt2| 71 m/s^2 (seed 3). Beyond the lab bench's
# (config/bench_cdaq9188.yaml: stroke 0.04 m): there, play identify_noise_lab.yaml.
# Play it with `fosusp up --sim --run config/runs/identify_noise.yaml`, then `fosusp identify BAG`.
road:
  type: iso8608
  class: C          # ISO 8608 road class
  speed: 20.0       # vehicle speed the profile is generated for [m/s]
  duration: 60.0    # [s], ramps included (the actuator windows the profile with them)
  seed: 3           # the same profile every time
band_limit: 25.0    # low-pass cut-off of the played profile [Hz]
ramp_in: 1.0        # cosine ramp-in [s]
ramp_out: 1.0       # cosine ramp-out [s]
