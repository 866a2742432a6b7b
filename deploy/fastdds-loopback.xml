<?xml version="1.0" encoding="UTF-8" ?>
<!-- Default transport of every bench process on Fast DDS: UDP on 127.0.0.1 only, discovery
     included (unicast to local peers, no multicast), no shared memory. Embedded in the binaries
     at build time; a user's FASTRTPS_DEFAULT_PROFILES_FILE replaces it. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>hil_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Participant indices probed on each initial peer: enough for a run with spare
             controllers and tools (Cyclone side: MaxAutoParticipantIndex). -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <!-- Cyclone DDS's receive buffer (1 MiB asked, 2 MiB granted): with the kernel's
             208 KiB a lockstep supervisor behind by a moment lost thousands of datagrams a
             run, and each loss held the samples after it until repaired. -->
        <receiveBufferSize>1048576</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="hil_loopback" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>hil_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
