<?xml version="1.0" encoding="UTF-8" ?>
<!-- Default transport of every bench process on Cyclone DDS: 127.0.0.1 only, no multicast,
     discovery by unicast to local participant indices (which Fast DDS's initial peers probe
     too). Embedded in the binaries at build time; a user's CYCLONEDDS_URI replaces it. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
