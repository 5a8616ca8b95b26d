<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant discovery for the graph's processes, which all start at once.
  Fast DDS's defaults announce a new participant 5 times 0.1 s apart, then every 3 s: in
  a launched graph the nodes' first announcements are often missed, and they became
  visible to each other only after the next periodic one (lockstep start-up 4.3-4.6 s
  to the first sample; 2.5 s with this profile, AMD EPYC 2.4 GHz, 2 cores).
  Here: 20 announcements 0.1 s apart, then every 0.25 s (a few small UDP datagrams
  per second per peer). The lease (how long a silent participant is kept) stays at
  Fast DDS's default.

  lamost-mount-launch sets FASTRTPS_DEFAULT_PROFILES_FILE to this file for its
  processes unless it is set already; for nodes started on their own:
    export FASTRTPS_DEFAULT_PROFILES_FILE=<share/lamost_mount>/config/fastdds_profile.xml
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="lamost_mount_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
            <initialAnnouncements>
              <count>20</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
