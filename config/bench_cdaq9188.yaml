# The lab bench: NI cDAQ-9188 (Ethernet CompactDAQ) with an NI 9234, an NI 9215 and an NI 9263,
# wired to the INSTRON 8800 controller and the motor drive. `fosusp up --hw --bench FILE` checks
# this file and the hardware it names before anything starts (preflight: driver, chassis, modules,
# channels), and daq_node's NI-DAQmx backend builds every task from it.
# Checked against the real module types (fosusp_core.bench_config): a rate a module cannot run, a
# range beyond its volts, a scale with zero slope, an unknown key or module are refused, one line each.
# SI units throughout; each value's unit is in its comment. Write floats with a dot (1.0e-3).
# The numbers below are the sample bench's: take scales, offsets and limits from your own sensor
# calibration sheets and the controller's set-up before a run.
description: FO-ISD quarter-car bench, INSTRON 8800 + cDAQ-9188

chassis:
  name: cDAQ1               # NI-DAQmx device name of the chassis (NI MAX / nidaqmxconfig)
  product: cDAQ-9188        # chassis type: 8 slots, 3 AI timing engines, 1 AO timing engine

rate_hz: 1000.0             # bench rate [Hz]: every published sample and every AO update
block_size: 50              # samples per published block [-] (20 blocks/s at 1 kHz)

acquisition:
  # The NI 9234 (24-bit delta-sigma) runs only at 51200/n Hz, n = 1..31 (1651.6 .. 51200 Hz), so
  # it cannot sample at 1000 Hz. Modes:
  #   direct   one AI task at rate_hz (only if every AI module can run it: not with an NI 9234 at 1 kHz)
  #   resample one AI task at acquisition.rate_hz with every channel, polyphase-resampled to rate_hz
  #            (the resampler delays every channel alike: 10 samples = 10 ms at 3200 -> 1000; the channels
  #            are NOT aligned: body_acc lags by the NI 9234's own filter delay, below)
  #   split    the NI 9215 channels in their own task at rate_hz (no resampling delay on the loop's
  #            signals), the NI 9234 channels at acquisition.rate_hz, resampled; one start trigger
  # Clocks: with the NI 9234 in a task, its own timebase (13.1072 MHz +-50 ppm) clocks that task; the AO
  # (1 kHz cannot be divided from it) runs on the chassis timebase, up to ~100 ppm apart (0.36 s an hour).
  # The backend measures that drift (ao_drift_ppm in the diagnostics and the run record) and keeps the AO
  # lead on the AO's own clock. In split mode the two AI tasks drift apart the same way: measured and
  # reported (ai_split_drift_ppm, ai_split_offset_samples), NOT corrected; use resample for long runs.
  mode: resample
  rate_hz: 3200.0           # AI rate of the delta-sigma channels [Hz] (51200/16); 50 samples at 1 kHz = 160 here
  # The NI 9234 adds its own filter delay (datasheet 38.4/fs + 3.2e-6 s: 12.0 ms at 3200 Hz) to body_acc,
  # so body_acc lags the NI 9215 channels by it. The backend reads the delay back from NI-DAQmx
  # (ai_filter_delay), does not shift the other channels (that would delay the loop's own signals), and
  # records every channel's delay in the run record (daq.json: hardware.channels.*.delay_s).

buffer_seconds: 4.0         # DAQmx buffer per task [s]
read_timeout: 1.0           # longest wait for one block [s]; beyond it the acquisition fails (read-timeout)
queue_blocks: 8             # blocks held between the reader thread and the node [-]; more are dropped and counted
ao_lead_blocks: 3           # AO written this many blocks ahead of the AI [-] (>= 2); a command leaves the AO
                            # ao_lead_blocks x block period later (150 ms here): the e-stop response (still within
                            # the checked plan) and, in emulate mode, the drive current command are that late.
                            # Buffered AO over Ethernet cannot close a per-sample loop; a smaller block_size
                            # shortens it. Commands may jitter by (ao_lead_blocks - 1) blocks before a moving
                            # actuator is stopped by the backend (command-underrun)
# Every task starts on the master AI task's own start trigger: the backend reserves that task and asks
# NI-DAQmx for the terminal (the chassis picks the timing engine then). It is not a setting here: a
# `start_trigger:` key is refused, since a fixed terminal works only if NI-DAQmx picks that engine.

modules:                    # C Series modules by slot (device names default to <chassis>Mod<slot>)
  - slot: 1
    product: NI 9234        # 4 AI, ±5 V, IEPE 0 or 2 mA, 24-bit delta-sigma, 51200/n Hz
  - slot: 2
    product: NI 9215        # 4 AI, ±10 V, 16-bit SAR, simultaneous, up to 100 kS/s/ch
  - slot: 3
    product: NI 9263        # 4 AO, ±10 V, 16-bit, up to 100 kS/s/ch
  # - slot: 4               # a second NI 9215 for the network port's inputs (port_voltage, port_current below)
  #   product: NI 9215

inputs:                     # every channel of /rig/daq/samples, in SI units
  body_acc:                 # sprung-mass accelerometer (IEPE) [m/s^2]
    kind: accel
    slot: 1
    channel: 0              # ai0
    sensitivity: 100.0      # accelerometer sensitivity [mV/g] (calibration sheet)
    excitation: 0.002       # IEPE excitation current [A] (NI 9234: 0.002; 0.0 turns IEPE off)
    coupling: AC            # AC or DC; IEPE needs AC (NI-DAQmx refuses IEPE with DC, error -201172); default:
                            # AC with IEPE, DC without
    highpass_hz: 0.5        # AC coupling's -3 dB corner [Hz] (NI 9234 datasheet, typical; first-order high-pass):
                            # at the 1-2 Hz body mode it takes 0.97-0.26 dB and leads by 27-14 degrees; set the
                            # measured value if you have one (reported in the run record)
    min: -200.0             # expected range [m/s^2] (±20 g: 2.04 V at 100 mV/g, within ±5 V)
    max: 200.0
    offset: 0.0             # calibration offset subtracted [m/s^2]
  working_space:            # laser displacement sensor across the strut [m]
    kind: voltage
    slot: 2
    channel: 0
    scale:                  # DAQmx custom linear scale: value = slope * V + intercept
      slope: 0.005          # [m/V] (±10 V = ±50 mm)
      intercept: 0.0        # [m]
    min: -0.045             # expected range [m] (9 V)
    max: 0.045
    offset: 0.0             # zero of the laser at the static ride height, subtracted [m]
  relative_velocity:        # strut relative velocity [m/s]
    derive: working_space   # backward difference of working_space at the acquisition rate, then resampled
  tyre_load:                # load cell under the tyre patch (through its amplifier) [N]
    kind: voltage
    slot: 2
    channel: 1
    scale:
      slope: 1000.0         # [N/V] (±10 V = ±10 kN)
      intercept: 0.0        # [N]
    min: -10000.0           # [N]
    max: 10000.0
    offset: 0.0             # static load subtracted, so tyre_load is the dynamic load [N]
  actuator_disp:            # INSTRON 8800 LVDT position monitor output [m]
    kind: voltage
    slot: 2
    channel: 2
    scale:
      slope: 0.005          # [m/V] (±10 V = ±50 mm actuator range)
      intercept: 0.0        # [m]
    min: -0.05              # [m]
    max: 0.05
    offset: 0.0             # [m]
  # The network port, measured (optional, both or either): the motor's terminal voltage and current,
  # acquired with the other channels and published beside them. Uncomment with the NI 9215 in slot 4.
  # port_voltage:           # motor terminal voltage through a 4:1 divider [V]
  #   kind: voltage
  #   slot: 4
  #   channel: 0
  #   scale:
  #     slope: 4.0          # [V/V] (divider ratio: ±10 V at the module = ±40 V at the motor)
  #     intercept: 0.0      # [V]
  #   min: -40.0            # [V]
  #   max: 40.0
  #   offset: 0.0           # [V]
  # port_current:           # motor current: Hall current transducer (or a shunt and its amplifier) [A]
  #   kind: voltage
  #   slot: 4
  #   channel: 1
  #   scale:
  #     slope: 2.0          # [A/V] (transducer output: ±10 V = ±20 A)
  #     intercept: 0.0      # [A]
  #   min: -20.0            # [A]
  #   max: 20.0
  #   offset: 0.0           # zero-current output of the transducer, subtracted [A]

outputs:                    # NI 9263 channels, one AO task at rate_hz on the AI start trigger
  displacement:             # INSTRON 8800 external command input
    slot: 3
    channel: 0              # ao0
    scale: 200.0            # controller external command scale [V/m] (±10 V = ±50 mm)
    offset: 0.0             # volts at mid-stroke [V]; the AO starts from where the actuator is (read back on
                            # actuator_disp) and ramps a run in from there, so the controller's setpoint and the
                            # LVDT must agree in metres
  current:                  # motor drive current command input (emulate mode)
    slot: 3
    channel: 1              # ao1
    scale: 2.0              # drive current per volt [A/V]
    offset: 0.0             # volts at 0 A [V]
    limit: 10.0             # largest |current| commanded [A] (5 V here; limit/scale + |offset| must be <= 10 V)

limits:                     # actuator limits (fosusp_core.actuation.ActuatorLimits); stroke * |scale| + |offset|
  stroke: 0.04              # largest |displacement| about mid-stroke [m]  (8 V here, within ±10 V)
  velocity: 0.5             # largest |velocity| [m/s]
  acceleration: 50.0        # largest |acceleration| [m/s^2]
  stop_time: 0.5            # an e-stop reaches rest within [s]
  load: 15000.0             # load limit [N]: |static wheel load - dynamic tyre load| (the actuator's force) beyond it
                            # faults the run: 0 A on the current output, the actuator ramps to rest. daq_node checks every
                            # tyre_load sample, the static wheel load from the strut's quarter car ((ms + mu) g, 7232 N for
                            # the presets); keep it within what tyre_load reads (static + 10 kN here) and at or below the
                            # controller's own limit detector, which stays the first line. Optional: without it fosusp
                            # does not watch the load

drive:                      # the motor drive (fosusp_core.emulation_io)
  bandwidth: 2000.0         # -3 dB bandwidth of the drive's current loop [Hz]; the emulation margin check uses it

# Emulate mode needs a loop that closes within one sample. This cDAQ's buffered AO declares
# ao_lead_blocks x block period of transport delay (150 ms here, plus the velocity's 10 ms of
# resampling), far beyond what an emulated network tolerates. For emulation, add a device with
# hardware-timed single-point sampling (an NI X Series board in the bench PC) and wire the velocity
# transducer and the drive's current command input to it; the declared loop delay is then one sample.
# emulation:
#   device: Dev1            # NI-DAQmx device name of the board (NI MAX / nidaqmxconfig)
#   product: PCIe-6343      # PCIe-6321, PCIe-6323, PCIe-6343, PCIe-6363 or PXIe-6363 (not a C Series module)
#   rate_hz: 1000.0         # loop rate [Hz]: one velocity read and one current write per sample clock
#   late_limit: 3           # late samples in a row before the loop faults and sets 0 A [-] (1..100)
#   velocity:               # strut relative velocity transducer [m/s]
#     channel: 0            # ai0
#     terminal: diff        # default, diff, rse or nrse
#     scale:
#       slope: 0.1          # [m/s per V] (±10 V = ±1 m/s)
#       intercept: 0.0      # [m/s]
#     min: -1.0             # expected range [m/s]
#     max: 1.0
#     offset: 0.0           # calibration offset subtracted [m/s]
#   current:                # motor drive current command input
#     channel: 0            # ao0
#     scale: 2.0            # drive current per volt [A/V]
#     offset: 0.0           # volts at 0 A [V]
#     limit: 10.0           # largest |current| commanded [A] (limit/scale + |offset| <= 10 V)
