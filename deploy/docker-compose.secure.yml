# DDS Security for the deployment of docker-compose.yml (./swarm up --secure, docs/deploy.md,
# "Security"): on top of it,
#   docker compose -p swarm -f deploy/docker-compose.yml -f deploy/docker-compose.secure.yml up
# with SWARM_CERTS the directory ./swarm certs made. Each service gets its own identity,
# read-only, where Docker puts secrets (/run/secrets); the programs read SWARM_SECURITY.
# Bind mounts rather than compose's `secrets:`, which needs file format 3 (this file and its
# base are 2.4, for cpu_shares); the effect is the same: the files never enter the image.
version: "2.4"

services:
  learner:
    environment:
      SWARM_SECURITY: /run/secrets/swarm
    volumes:
      - ${SWARM_CERTS:?set SWARM_CERTS to the directory of ./swarm certs}/learner:/run/secrets/swarm:ro

  actor:
    environment:
      SWARM_SECURITY: /run/secrets/swarm
    volumes:
      - ${SWARM_CERTS:?set SWARM_CERTS to the directory of ./swarm certs}/actor:/run/secrets/swarm:ro
