<?xml version="1.0" encoding="UTF-8" ?>
<!--
  fastdds_loopback.xml for sim-clock runs: the same localhost-only transport, and each
  participant announces itself 30 times 0.1 s apart after it starts (Fast DDS: 5), then
  every 3 s as there.  The orchestrator starts the plant last, once the other nodes are
  connected; with 5 announcements it found them only at their next periodic one (a
  2.4 s wait on average).  Not for the wall clock: the plant's own announcements, sent
  from its pinned CPU through the first 3 s of a run, made the servo miss periods
  (docs/developer-notes.md).  ywagon_common.ros_runtime.use_loopback_transport picks
  this file when YWAGON_FAST_DISCOVERY is 1 (the orchestrator sets it on the sim clock);
  test_fast_discovery_profile_is_the_loopback_profile_with_its_announcements keeps the
  two files the same but for the discovery_config element.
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
          <discovery_config>
            <initialAnnouncements>
              <count>30</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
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
