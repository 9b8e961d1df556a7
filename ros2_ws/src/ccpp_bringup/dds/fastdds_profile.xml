<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for ccpp (scripts/env.sh and the ccpp_bringup launch files point
  FASTDDS_DEFAULT_PROFILES_FILE here).
  A ZED HD720 PointCloud2 is 1280 x 720 x 16 B = 14.7 MB. With the default 0.5 MB shared-memory
  segment such a cloud falls back to fragmented UDP, where best-effort QoS loses it. A 64 MB segment
  carries several clouds between processes on this host; UDPv4 stays for other hosts.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>ccpp_shm</transport_id>
      <type>SHM</type>
      <segment_size>67108864</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>ccpp_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="ccpp_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>ccpp_shm</transport_id>
        <transport_id>ccpp_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
