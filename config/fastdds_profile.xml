<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS defaults for the hydraulic_axis processes, loaded only when neither
  FASTRTPS_DEFAULT_PROFILES_FILE nor FASTDDS_DEFAULT_PROFILES_FILE is set
  (hydraulic_axis.ros.util.use_dds_profile). A profile of your own replaces it.

  Two periods of Fast DDS, both 3 s by default, are shortened:

  leaseAnnouncement (participant): how often a participant announces itself after its first
  few announcements. When a new process missed those (seen on this 2-core machine about one
  start in three), it found the others only at the next announcement: hydraulic-axis run took
  7-10 s instead of 5 s. 500 ms; the lease duration stays at its 20 s default.

  heartbeatPeriod (writers): a reliable reader acknowledges, and asks for a lost sample again,
  only when a heartbeat arrives; a writer that has stopped publishing (the valve node at the
  end of its program, the plant on SIGINT) therefore waited up to 3 s before it could be sure
  every subscriber had everything, and a sample lost in transport stayed lost for as long.
  100 ms bounds both; the extra traffic is one small message per writer and reader every
  100 ms.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="hydraulic_axis_participant" is_default_profile="true">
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
  <data_writer profile_name="hydraulic_axis_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
