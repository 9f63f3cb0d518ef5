<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS settings of the bench's writers that the ROS QoS cannot express (see
  bench_nodes/dds_profile.py). rmw_fastrtps starts every DataWriter from this default profile
  and then applies the node's ROS QoS (reliability, history, depth, durability, liveliness) on
  top, so only what is set here changes.

  heartbeat_period: a reliable writer announces what it holds this often. A message dropped in
  transport (a full shared-memory port when a reader is busy) is resent only after the reader
  has seen a heartbeat; inside a stream the piggybacked heartbeats do that, but the last messages
  of a run wait for the periodic one. Fast DDS's default of 3 s let the recorder close a bag
  before the tail of a 1 kHz stream was repaired; 50 ms lets the 0.3 s drain cover it.
  Keep it equal to fosusp_core.contract.WRITER_HEARTBEAT_S.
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
