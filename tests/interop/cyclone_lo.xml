<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for the interop tests: loopback only, SPDP by multicast on lo (tests/netns.sh
     turns it on), socket buffers large enough for PointCloud2 tiles. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="true"/>
      </Interfaces>
      <AllowMulticast>true</AllowMulticast>
    </General>
    <Internal>
      <SocketReceiveBufferSize min="default"/>
    </Internal>
  </Domain>
</CycloneDDS>
