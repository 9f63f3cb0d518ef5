# What one node has to say about a run once it has ended: counts, latency statistics, faults,
# deadline misses, its guard. Recorded in the run's bag beside the data, so the bag is the run's
# one record. The summary is plain JSON with units in its keys.
std_msgs/Header header   # stamp: when the summary was made
string run_id
string node              # the node that wrote it (sim_rig, daq, circuit_model, actuator)
string summary_json      # the summary: a JSON object
