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

  leaseAnnouncement: a participant announces itself this often after its first half second of
  announcements. A participant that joins after another's first announcements may learn of it
  only from the next periodic one: with Fast DDS's default of 3 s, most bring-ups of the bench
  graph waited 2.5-3 s for one node (a session up in 5.0-6.0 s on an idle machine); with 0.5 s,
  in 2.8-3.3 s. Keep it equal to fosusp_core.contract.PARTICIPANT_ANNOUNCEMENT_S.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="fosusp_bench_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>500000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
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
