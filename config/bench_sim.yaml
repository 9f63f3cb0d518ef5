# The simulated bench graph: `fosusp up --sim` (and `fosusp demo`) start it from this file.
# SI units throughout; each value's unit is in its comment. ROS parameters are typed: a whole
# number (2) where a node declares a float is given to it as that float (2.0).
mode: lockstep              # lockstep (deterministic, as fast as the graph allows) | realtime (1 kHz wall clock)
executor: events            # rclpy executor of every node: events (EventsExecutor) | single_threaded
rate_hz: 1000.0             # bench sample rate [Hz]
suspension: config/suspensions/fo_isd.yaml  # strut on the rig: a suspension YAML (relative to the repository) or preset:NAME
run_dir: out/runs           # fosusp up's session: bags/<run_id>/ (each run's one record) and .logs/<UTC time>-<pid>/<node>.log (relative to the repository)
startup_timeout: 60.0       # longest wait for every node to come up and activate [s]
oustaloup:                  # realisation of fractional elements, shared by the rig and the circuit model
  cells: 10                 # Oustaloup cells per fractional element
  band_low: 6.283185307179586e-3   # lower band edge [rad/s] (1 mHz)
  band_high: 6283.185307179586     # upper band edge [rad/s] (1 kHz)
force_per_current: 0.0      # motor force constant Kf [N/A]; 0.0 takes sqrt(Ke) (kt_motor = ke_motor)
liveliness_lease: 0.03      # DDS liveliness lease of /rig/circuit/state [s]: how soon a dead circuit model shows
play_unsafe_emulation: false  # true: emulate a network beyond its delay margins (to watch the passivity guard); the simulated rig only
nice:                       # process niceness per node (0 .. 19): who yields when the CPUs are short
  daq: 5                    # the DAQ tap is off the loop (it only keeps the run's record)
realtime:                   # scheduling of a wall-clock loop (mode realtime, the lab's graph); lockstep uses lockstep:
  priority:                 # SCHED_FIFO priority per node (1 .. 98)
    sim_rig: 50             # the loop's clock: publishes each sample at its tick
    circuit_model: 50       # answers each sample within the period
    actuator: 40            # commands, `lead` samples ahead of the rig
  cpus:                     # CPUs per node (a CPU the machine lacks is reported and not taken)
    sim_rig: [0]
    circuit_model: [1]      # the DAQ tap and the actuator go where there is room (pinned beside the rig, the DAQ lost samples)
  cpu_latency: 0.0          # CPU idle latency held while the graph is up [s] (0: CPUs poll, not sleep); null: leave it
lockstep:                   # placement of the as-fast-as-it-goes loop (mode lockstep); no priorities here
                            # (tuned on the 2-core CI machine: on a bigger PC give the off-loop readers CPUs of their own)
  cpus:                     # CPUs per node: each step is a hand-over rig -> circuit model -> rig, cheapest on one CPU
    sim_rig: [0]
    circuit_model: [0]
    daq: [1]                # the off-loop readers on the other CPU
    actuator: [1]
    recorder: [1]           # fosusp campaign's recorder, when there is one
  cpu_latency: 0.0          # CPU idle latency held while the graph is up [s] (0: CPUs poll, not sleep); null: leave it

nodes:
  sim_rig:
    electrical: emulated    # emulated (drive follows the circuit model's current) | built (network on the motor)
    drive:                  # the emulated motor drive (electrical: emulated)
      delay: 0.0            # loop delay of each current command [s], whole samples (the cDAQ's buffered AO: 0.15)
      bandwidth: 0.0        # current-loop bandwidth [Hz] (0.0: ideal)
      current_limit: 30.0   # largest |current| commanded [A]: a larger command is clamped to it and counted in the
                            # run summary, as the lab's drive does (config/bench_cdaq9188.yaml outputs.current.limit,
                            # 10 A there). Not the lab's 10 A here: with the reconstructed motor (Kf = sqrt(Ke) =
                            # 83.6 N/A, force_per_current) the shipped ISD runs ask up to 25.1 A (identify_noise;
                            # paper_bench up to 24.4 A, at its bump), and 10 A would clamp them all (the campaign's
                            # check and fosusp up --run warn before, from a forecast; fosusp validate and the
                            # campaign report after); set 10.0 to play the lab's drive
    load_limit: 25000.0     # load limit detector [N]: |static wheel load - dynamic tyre load| beyond it faults the run
    actuator:               # INSTRON 8800 servo-hydraulic position loop
      natural_frequency: 80.0   # closed-loop natural frequency [Hz] (0.0: ideal actuator)
      damping: 0.7              # damping ratio [-]
      delay: 1.0e-3             # transport delay of the command [s], whole samples
    sensors:
      accel_noise: 5.0e-3       # accelerometer noise [m/s^2 RMS] (IEPE, ~0.5 mg)
      laser_resolution: 1.0e-6  # laser displacement quantisation [m]
      load_noise: 2.0           # load-cell noise [N RMS]
      # The port (electrical: built, /rig/daq/port), as the lab bench file's port inputs read it: NI 9215
      # inputs (±10.4 V, 16 bit: 1 LSB 0.32 mV, its noise about that), the voltage behind a 4:1
      # divider, the current from a Hall transducer of ±20 A (config/bench_cdaq9188.yaml).
      port_voltage_noise: 1.5e-3  # motor terminal voltage noise [V RMS]: the module's ~0.35 mV x 4
      port_current_noise: 0.02    # port current noise [A RMS]: 0.1 % of the transducer's 20 A, wideband
                                  # (the NI 9215 has no anti-aliasing filter: all of it is in the samples)
      seed: 1                   # noise seed (the same noise every run; the port's is a stream of its own)
    circuit_timeout: 0.03   # lockstep: a circuit state this late from a circuit model not alive is a FAULT [s]
    stall_timeout: 5.0      # lockstep: a circuit state this late is a FAULT even from a live model [s]
    command_timeout: 2.0    # wall time an actuator command may take before the run ends [s]
    missing_limit: 20       # realtime: consecutive cycles without circuit state before FAULT
    deadline_tolerance: 5.0e-4  # realtime: a sample later than this after its tick is a miss [s]
    spin_margin: 2.0e-4     # realtime: poll (instead of wait) this long before each tick [s]
  daq:
    backend: sim            # acquisition backend: sim (reads the simulated rig)
    poll_period: 0.005      # the rig's samples wait in the reader and are taken this often [s]
  circuit_model:
    mode: emulate           # emulate (current command for the drive) | monitor (prediction only)
    network: suspension     # the suspension's network | none (a passive strut)
    guard:                  # passivity guard (emulate mode): stops a run whose emulated port delivers energy
      energy_limit: 1.0     # energy the port may deliver over the run or one window [J]
      window: 1.0           # sliding window of the observer [s]
                            # loop_delay [s]: taken from sim_rig's drive.delay (the bench file's on --hw)
  actuator:
    limits:
      stroke: 0.1           # largest |displacement| about mid-stroke [m]
      velocity: 1.2         # largest |velocity| [m/s]
      acceleration: 150.0   # largest |acceleration| [m/s^2]
      stop_time: 0.5        # an e-stop reaches rest within [s]
    ramp_in: 1.0            # cosine ramp-in [s]
    ramp_out: 1.0           # cosine ramp-out [s]
    watchdog_timeout: 0.5   # wall time without feedback samples before the actuator stops [s]
    lead: 10                # commands sent ahead of the last sample received (takes it off the loop)
    poll_period: 0.002      # the samples that pace the commands are taken this often [s]; << lead / rate
