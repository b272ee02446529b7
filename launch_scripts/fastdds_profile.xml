<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS profile for rclpy peers of our nodes (FASTRTPS_DEFAULT_PROFILES_FILE).
     RustDDS sends 640x480 rgb8 frames in bursts that overflow Fast DDS's default
     socket receive buffer (rclpy then sees ~10% of frames); 4 MiB receive buffers
     fix that. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_large_buffers</transport_id>
      <type>UDPv4</type>
      <sendBufferSize>4194304</sendBufferSize>
      <receiveBufferSize>4194304</receiveBufferSize>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="auv_default" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>udp_large_buffers</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <listenSocketBufferSize>4194304</listenSocketBufferSize>
      <sendSocketBufferSize>4194304</sendSocketBufferSize>
    </rtps>
  </participant>
</profiles>
