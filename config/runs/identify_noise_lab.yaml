# Identification run for the lab bench: 60 s of band-limited random excitation for `fosusp identify`.
# identify_noise.yaml at half its amplitude (ISO 8608 Class B instead of C, the same profile
# shape, seed 3), so that it plays within the lab actuator limits of config/bench_cdaq9188.yaml
# (stroke 0.04 m, 0.5 m/s, 50 m/s^2): largest |z| 0.028 m, |dz/dt| 0.40 m/s, |d2z/dt2| 35 m/s^2.
# The Class C spec breaks that stroke (0.056 m) and `fosusp up --hw --run` refuses it up front.
# Half the excitation over the same sensor noise: on the simulated loop (FO-ISD, the bench's sensor
# noise) k, c, b, alpha and beta come out as with the Class C spec, their intervals 1.7 x as wide.
# Play it with `fosusp up --hw --bench config/bench_cdaq9188.yaml --run config/runs/identify_noise_lab.yaml`.
road:
  type: iso8608
  class: B          # ISO 8608 road class
  speed: 20.0       # vehicle speed the profile is generated for [m/s]
  duration: 60.0    # [s], ramps included (the actuator windows the profile with them)
  seed: 3           # the same profile every time
band_limit: 25.0    # low-pass cut-off of the played profile [Hz]
ramp_in: 1.0        # cosine ramp-in [s]
ramp_out: 1.0       # cosine ramp-out [s]
