# The motor's terminal voltage and current, measured (NI 9215 input, shunt or current transducer;
# the simulated rig with the network built on the motor). A block of N samples on the clock of
# /rig/daq/samples: seq is the sequence number of the DaqSamples sample the first one belongs to.
std_msgs/Header header       # stamp: acquisition time of the first sample
uint64 seq                   # sequence number of the first sample; the next block starts at seq + N
float64 sample_period        # time between samples [s]
float64[] voltage            # motor terminal voltage [V]
float64[] current            # network current [A], positive for a positive voltage into a passive network
