<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS defaults for the hydraulic_axis processes, loaded only when neither
  FASTRTPS_DEFAULT_PROFILES_FILE nor FASTDDS_DEFAULT_PROFILES_FILE is set
  (hydraulic_axis.rosutil.use_dds_profile). A profile of your own replaces it.

  heartbeatPeriod: Fast DDS's default is 3 s. A reliable reader acknowledges, and asks for a
  lost sample again, only when a heartbeat arrives; a writer that has stopped publishing (the
  valve node at the end of its program, the plant on SIGINT) therefore waited up to 3 s before
  it could be sure every subscriber had everything, and a sample lost in transport stayed lost
  for as long. 100 ms bounds both; the extra traffic is one small message per writer and
  reader every 100 ms.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="hydraulic_axis_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
