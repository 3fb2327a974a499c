<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS for a learner and actors on several hosts (docs/deploy.md, "Several hosts"),
  for processes or for containers on the host's network (network_mode: host; a container on
  a bridge advertises its bridge address, which other hosts cannot reach). The same file on
  every host:
    SWARM_DDS_INTERFACE   this host's interface towards the others (default eth0)
    SWARM_LEARNER_HOST    the learner host's name or address (required): every process sends
                          its participant announcements there; the learner answers the
                          actors it hears from, so it needs no list of them
  Unicast only (multicast rarely crosses routers, and Cyclone 0.10 does not re-join a group
  on an interface that went away). Domain 0, participant index i (0..MaxAutoParticipantIndex,
  one per DDS process on a host): UDP 7410+2i (discovery) and 7411+2i (data) must reach
  every host, both ways.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="${SWARM_DDS_INTERFACE:-eth0}"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>65000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- Above the number of DDS processes on any one host (ports 7410-7469 here). -->
      <MaxAutoParticipantIndex>29</MaxAutoParticipantIndex>
      <!-- Announcements every 2 s: a restarted learner finds its actors within seconds. -->
      <SPDPInterval>2s</SPDPInterval>
      <Peers><Peer address="${SWARM_LEARNER_HOST}"/></Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="4MiB"/>
      <SocketSendBufferSize min="4MiB"/>
      <Watermarks><WhcHigh>512KiB</WhcHigh></Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
