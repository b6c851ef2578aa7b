<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Localhost-only discovery and transport for the ywagon nodes, without shared memory.

  ywagon_common.ros_runtime.use_loopback_transport() points Fast DDS 2.14 at this file
  (FASTRTPS_DEFAULT_PROFILES_FILE) and sets ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
  (rmw_fastrtps then leaves the transports to the profile), when the user asked for
  LOCALHOST.  The participant talks UDPv4 on 127.0.0.1 only (discovery and data, no
  multicast, peers found by unicast on the loopback address), which is stricter than
  rmw's LOCALHOST (that binds 0.0.0.0).  Shared memory is left out: its port health
  check sleeps 333 ms, holding the participant's send lock, when a process that joins
  (ros2 topic echo, a recorder) is first sent to: a stalled control loop.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>ywagon_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="ywagon_loopback" is_default_profile="true">
      <rtps>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <userTransports><transport_id>ywagon_udp_loopback</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
