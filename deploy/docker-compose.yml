# A learner and any number of actors on one host, over Cyclone DDS on this project's bridge
# network (docs/deploy.md):
#   deploy/build-images.sh
#   docker compose -p swarm -f deploy/docker-compose.yml up -d --scale actor=28
# or `./swarm up --actors 28` / `./swarm down`, the same as project "swarm". Tested with the
# standalone docker-compose 1.29 (file format 2.4, which the compose plugin reads too; the
# plugin itself was not available to test). Settings come
# from the environment (or a .env file beside this one); every actor replica is the same,
# with no per-replica setting.
version: "2.4"

x-swarm: &swarm
  image: ${SWARM_IMAGE:-swarm:latest}
  networks: [swarm]
  # The DDS configuration for this network (deploy/cyclonedds/compose.xml), mounted so that
  # it can be changed without rebuilding the image; SWARM_DDS_CONFIG picks another file
  # (e.g. ./cyclonedds/compose-multicast.xml, docs/deploy.md).
  volumes:
    - ${SWARM_DDS_CONFIG:-./cyclonedds/compose.xml}:/etc/swarm/cyclonedds.xml:ro

services:
  learner:
    <<: *swarm
    command: ["learner"]
    networks:
      swarm:
        # Fixed, outside the actors' range: the address the actors' DDS resolved at their
        # start stays the learner's when it is restarted or re-created.
        ipv4_address: ${SWARM_LEARNER_IP:-10.231.64.2}
    environment:
      CYCLONEDDS_URI: file:///etc/swarm/cyclonedds.xml
      SWARM_RUN: ${SWARM_RUN:-swarm}
      SWARM_CONFIG: ${SWARM_CONFIG:-configs/ppo.pbtxt}
      SWARM_SCENARIO: ${SWARM_SCENARIO:-scenarios/exp1a_formation.pbtxt}
      SWARM_CONFIG_EXTRA: ${SWARM_CONFIG_EXTRA:-}
      SWARM_STEPS: ${SWARM_STEPS:-20000000}
      SWARM_STALL_S: ${SWARM_STALL_S:-120}
    volumes:
      - ${SWARM_DDS_CONFIG:-./cyclonedds/compose.xml}:/etc/swarm/cyclonedds.xml:ro
      # Checkpoints, metrics.csv, status.json outlive the container: a restarted or
      # re-created learner resumes from the newest checkpoint here.
      - runs:/runs
    # CPU weight of the learner's cgroup against each actor's (1024): every container is a
    # cgroup of its own, so at the default the learner would get 1/(N+1) of a busy host and
    # its DDS receive thread would fall behind N actors (docs/deploy.md, "28 actors").
    cpu_shares: 16384
    # A crash restarts it, and it resumes; a finished run (exit 0) stays finished. (Docker
    # leaves a container stopped by hand, `docker stop` or `docker kill`, stopped.)
    restart: on-failure
    # SIGTERM: it writes a final checkpoint before it exits.
    stop_grace_period: 60s
    # The entrypoint's config file and the healthcheck's record: off the container's
    # (fuse-)overlay filesystem.
    tmpfs: [/tmp]
    healthcheck:
      # Healthy while status.json is fresh and `updates` grew in the last SWARM_STALL_S.
      test: ["CMD", "swarm-entrypoint", "health", "learner"]
      # Each check is a process started in the container (docker exec): every 30 s keeps 29
      # containers' checks cheap; 10 s, because at 28 actors on 2 cores a check sometimes
      # took more than 5.
      interval: 30s
      timeout: 10s
      retries: 3
      start_period: 120s

  actor:
    <<: *swarm
    command: ["actor"]
    environment:
      CYCLONEDDS_URI: file:///etc/swarm/cyclonedds.xml
      SWARM_RUN: ${SWARM_RUN:-swarm}
      SWARM_ENVS: ${SWARM_ENVS:-}
      SWARM_STALL_S: ${SWARM_STALL_S:-120}
    depends_on: [learner]
    # An actor waits for a learner that is away; one that dies is replaced (a new incarnation).
    restart: unless-stopped
    # Its status file (written every second) and the healthcheck's record.
    tmpfs: [/tmp]
    healthcheck:
      # Healthy while its status file is fresh and `fragments` grew in the last SWARM_STALL_S.
      test: ["CMD", "swarm-entrypoint", "health", "actor"]
      interval: 30s
      timeout: 10s
      retries: 3
      start_period: 120s

networks:
  swarm:
    # Loopback's MTU instead of Ethernet's 1500: Cyclone sends 64 KiB datagrams (MaxMessageSize
    # 65500B), which at 1500 leave every container as 45 IP fragments for the bridge and the
    # receiver to reassemble (docs/deploy.md, "MTU").
    driver_opts:
      com.docker.network.driver.mtu: "${SWARM_MTU:-65535}"
    # An explicit subnet: the learner's fixed address, and a container re-attached with
    # `docker network connect --ip` gets its old address back (DDS advertises the address a
    # process started with). Actors get addresses from ip_range (126 of them by default).
    ipam:
      config:
        - subnet: ${SWARM_SUBNET:-10.231.64.0/24}
          ip_range: ${SWARM_ACTOR_RANGE:-10.231.64.128/25}

volumes:
  runs:
