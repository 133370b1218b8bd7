<?xml version="1.0" encoding="UTF-8" ?>
<!-- autoflight's default Fast DDS participant profile (autoflight_common.dds): the participant
     announces itself to the participants it knows every 0.25 s instead of Fast DDS's 3 s, so
     that a node started after another one is matched by it within a fraction of a second
     instead of up to 3 s (Fast DDS answers a new participant's announcement at its next
     periodic one). Everything else is Fast DDS's and rmw_fastrtps's default; a user's own
     FASTRTPS_DEFAULT_PROFILES_FILE / FASTDDS_DEFAULT_PROFILES_FILE replaces this file. -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="autoflight_discovery" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
