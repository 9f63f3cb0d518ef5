<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS settings of the launcher's own participant (see bench_nodes/dds_profile.py): the bench
  writers' heartbeat period (fastdds_profiles.xml), and a shorter announcement period.

  leaseAnnouncement: a participant announces itself this often after its first half second of
  announcements. The launcher's participant is made before the nodes start, so the nodes miss
  its first announcements and learn of it from the next periodic one: with Fast DDS's default
  of 3 s, most bring-ups of the bench graph waited 2.5-3 s for that (a session up in 6.6-7.3 s);
  with 0.5 s, in 3.4-3.9 s. Keep it equal to fosusp_core.contract.PARTICIPANT_ANNOUNCEMENT_S.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="fosusp_launcher_participant" is_default_profile="true">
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
    <data_writer profile_name="fosusp_launcher_writer" is_default_profile="true">
      <times>
        <heartbeat_period>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeat_period>
      </times>
    </data_writer>
  </profiles>
</dds>
