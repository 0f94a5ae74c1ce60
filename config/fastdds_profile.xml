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

  Thread settings: the event thread and the UDP and shared-memory reception threads run at
  SCHED_FIFO 40, below the stepping threads (50) and the plant's executor (49). They process
  discovery and acknowledgements holding locks that a publish from a SCHED_FIFO thread takes;
  at normal scheduling, while two_axes.launch.py started, a plant stalled 10-16 ms in four
  runs of six and both plants 333-335 ms in one. The transports are the two built-in ones
  (shared memory and UDPv4, with their defaults), declared here only to carry the reception
  threads' settings. Where SCHED_FIFO 40 is not permitted, use_dds_profile hands Fast DDS a
  copy of this file without the thread settings (Fast DDS would log an error per thread).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>hydraulic_axis_shm</transport_id>
      <type>SHM</type>
      <default_reception_threads>
        <scheduling_policy>1</scheduling_policy>
        <priority>40</priority>
      </default_reception_threads>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>hydraulic_axis_udp</transport_id>
      <type>UDPv4</type>
      <default_reception_threads>
        <scheduling_policy>1</scheduling_policy>
        <priority>40</priority>
      </default_reception_threads>
    </transport_descriptor>
  </transport_descriptors>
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
      <userTransports>
        <transport_id>hydraulic_axis_shm</transport_id>
        <transport_id>hydraulic_axis_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <timed_events_thread>
        <scheduling_policy>1</scheduling_policy>
        <priority>40</priority>
      </timed_events_thread>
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
