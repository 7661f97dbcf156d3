<?xml version="1.0" encoding="UTF-8" ?>
<!-- What rmw_fastrtps sets up for ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (discovery through
     unicast to 127.0.0.1, participants 0..31, no multicast), but over UDP only: without the
     shared-memory transport rmw adds there. Loaded by ros_common.use_own_transport.
     4 MB receive buffers (the kernel caps them at net.core.rmem_max): a lockstep episode
     sends thousands of samples in milliseconds, and with the default buffers a recorder in
     another process lost its tail and never recovered it. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>piezo_udp</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="piezo_localhost_udp" is_default_profile="true">
      <rtps>
        <builtin>
          <!-- One unicast locator (its port from the participant id): no multicast locator. -->
          <metatrafficUnicastLocatorList>
            <locator/>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <userTransports><transport_id>piezo_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
