<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS on the compose network (deploy/docker-compose.yml; docs/deploy.md).
  Unicast discovery: every process sends its participant announcements to the learner
  service by name (docker's DNS; the compose file pins the learner's address so that a
  re-created learner is found where it was), with automatic participant indices, and the
  learner answers the actors it hears from, so it needs no list of them. Multicast stays
  off: it works on the bridge until a container is detached and re-attached
  (`docker network disconnect` / `connect`, a new eth1), after which Cyclone 0.10 never
  re-joins the multicast group on the new interface and that actor is lost for good;
  unicast to a fixed address recovers in a few seconds. Sizes as in the built-in loopback
  configuration (common/dds/dds.cpp): 64 KiB datagrams, 4 MiB socket buffers (the host's
  net.core.rmem_max and wmem_max must allow them), 512 KiB of writer history (about two
  parts in flight per actor; more only ages them, docs/benchmarks.md "Policy lag").
  ${SWARM_LEARNER_HOST} (default "learner") may be any host name or address.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="eth0"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>65000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- One process per container: index 0; a few spare for `docker exec` tools. -->
      <MaxAutoParticipantIndex>9</MaxAutoParticipantIndex>
      <!-- The learner hears of an actor only from the actor's own announcements: every 1 s
           instead of Cyclone's default, a restarted learner has its actors back within
           about 2 s instead of about 13 s (measured, docs/deploy.md). -->
      <SPDPInterval>1s</SPDPInterval>
      <Peers><Peer address="${SWARM_LEARNER_HOST:-learner}"/></Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="4MiB"/>
      <SocketSendBufferSize min="4MiB"/>
      <Watermarks><WhcHigh>512KiB</WhcHigh></Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
