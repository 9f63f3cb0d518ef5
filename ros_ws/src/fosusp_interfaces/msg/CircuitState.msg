# The external network's state, from the measured strut relative velocity.
std_msgs/Header header   # stamp: of the DAQ sample this state answers
uint64 seq               # equals the DAQ sample sequence number it answers
float64 velocity         # strut relative velocity zs' - zu' it answers [m/s]
float64 voltage          # motor terminal voltage (back-EMF) [V]
float64 current          # network current [A]; in emulate mode the motor-drive current command
float64 force            # strut force of the electrical part [N], tension positive like k (zs - zu)
uint8 MODE_MONITOR = 0
uint8 MODE_EMULATE = 1
uint8 mode
float64 delivered_energy # passivity observer: energy the port has delivered over the run [J] (negative: absorbed)
float64 delivered_window # the same over the observer's sliding window [J]
bool guard_tripped       # the port delivered more than the guard allows: the run is stopped, current 0
