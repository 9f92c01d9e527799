<?xml version="1.0" encoding="UTF-8" ?>
<!-- Optional Fast DDS profile for an rclpy / rclcpp subscriber of Parallax's large
     messages on a loaded host: UDPv4 only, with 4 MiB socket buffers (net.core.rmem_max
     here), so a burst of large messages (a 640x480 PointCloud2 is 3.7 MB) is not dropped
     by the kernel before Fast DDS reads it, and nothing waits for repair: the usual DDS
     tuning for large data (ROS 2's "DDS tuning" guide raises rmem for the same reason).
     Not needed: `parallax ros2` paces and repairs for Fast DDS's defaults, and its CI test
     runs on them (README, ROS 2 section). Pointed at by FASTDDS_DEFAULT_PROFILES_FILE. -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp_large_buffers</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="udp_large_buffers" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>udp_large_buffers</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
