<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS settings of the bench's participants and writers that the ROS QoS cannot express (see
  bench_nodes/dds_profile.py). rmw_fastrtps starts every participant and DataWriter from these
  default profiles and then applies its discovery range and the node's ROS QoS (reliability,
  history, depth, durability, liveliness) on top, so only what is set here changes.

  heartbeat_period: a reliable writer announces what it holds this often. A message dropped in
  transport (a full shared-memory port when a reader is busy) is resent only after the reader
  has seen a heartbeat; inside a stream the piggybacked heartbeats do that, but the last messages
  of a run wait for the periodic one. Fast DDS's default of 3 s let the recorder close a bag
  before the tail of a 1 kHz stream was repaired; 50 ms lets the 0.3 s drain cover it.
  Keep it equal to fosusp_core.contract.WRITER_HEARTBEAT_S.

  The participants keep Fast DDS's announcement period (3 s). A send to a reader SIGKILLed while
  it held its shared-memory port's lock waits up to 1 s, and announcements go to the dead
  participant's port too: with every node announcing itself every 0.5 s, a recorder killed
  mid-run left the rig hung for good in two full test runs of three. Only the launcher
  announces itself more often (fastdds_launcher_profiles.xml).
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <data_writer profile_name="fosusp_bench_writer" is_default_profile="true">
      <times>
        <heartbeat_period>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeat_period>
      </times>
    </data_writer>
  </profiles>
</dds>
