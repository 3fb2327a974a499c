<?xml version="1.0" encoding="UTF-8"?>
<!--
  The alternative to compose.xml, for comparison only (docs/deploy.md, "How the processes
  find each other in compose"): discovery by multicast on the compose bridge, no peers.
  Select it with SWARM_DDS_CONFIG=./cyclonedds/compose-multicast.xml. It trains, but an
  actor detached from the network and attached again does not come back.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="eth0"/></Interfaces>
      <AllowMulticast>true</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>65000B</FragmentSize>
    </General>
    <Internal>
      <SocketReceiveBufferSize min="4MiB"/>
      <SocketSendBufferSize min="4MiB"/>
      <Watermarks><WhcHigh>512KiB</WhcHigh></Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
