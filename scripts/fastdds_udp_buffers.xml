<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile for the rclpy side of Parallax's ROS 2 test: UDPv4 only, with 4 MiB
     socket buffers (net.core.rmem_max here), so a burst of large messages (a 640x480
     PointCloud2 is 3.7 MB) is not dropped by the kernel before Fast DDS reads it: the
     usual DDS tuning for large data (ROS 2's "DDS tuning" guide raises rmem for the same
     reason). Pointed at by FASTDDS_DEFAULT_PROFILES_FILE. -->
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
