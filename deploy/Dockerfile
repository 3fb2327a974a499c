# One image for both roles of a swarm run: `learner` or `actor` (deploy/entrypoint.sh).
#   docker build -f deploy/Dockerfile -t swarm .        (from the repository root)
# Multi-stage: the build stage has the toolchain and the -dev packages and builds only the two
# programs; the runtime stage has their shared libraries, the configs and the scenarios.
# On a machine without a registry, deploy/build-images.sh makes debian:bookworm-slim from
# Debian's packages first and then builds this file unchanged.

FROM debian:bookworm-slim AS build
# The packages of `./swarm setup` that the build needs (find_package in CMakeLists.txt asks
# for GTest and Google Benchmark too, and idl/ for ONNX's schema, although none is built here).
RUN apt-get -qq update \
 && DEBIAN_FRONTEND=noninteractive apt-get -qq install -y --no-install-recommends \
      cmake ninja-build g++ pkg-config libbullet-dev libprotobuf-dev protobuf-compiler \
      libgtest-dev libgmock-dev libbenchmark-dev libeigen3-dev cyclonedds-dev cyclonedds-tools \
      libspdlog-dev libjemalloc-dev libonnx-dev > /dev/null \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY CMakeLists.txt ./
COPY idl idl
COPY common common
COPY world world
COPY actor actor
COPY learner learner
COPY tools tools
# Only the two programs are built: empty tests/, bench/, fuzz/ and python/ instead of the real
# ones, so that editing a test or a benchmark (tests/deploy/compose.sh among them) does not
# invalidate the compile's layer cache, and the image needs no pybind11.
RUN mkdir tests bench fuzz python \
 && touch tests/CMakeLists.txt bench/CMakeLists.txt fuzz/CMakeLists.txt python/CMakeLists.txt
# OFF: runs on any x86-64. deploy/build-images.sh sets ON for images that stay on the CPU
# they were built on (the learner's GEMMs are 3-4x faster with -march=native, FACTS.md).
ARG SWARM_NATIVE=OFF
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSWARM_NATIVE=${SWARM_NATIVE} \
 && cmake --build build --target swarm_learner swarm_actor -j "$(nproc)" \
 && strip build/tools/swarm_learner build/tools/swarm_actor

FROM debian:bookworm-slim
# The shared libraries of the two programs (`ldd`): Cyclone DDS (it pulls iceoryx, unused
# here), Protobuf, Bullet, spdlog, fmt and jemalloc. gnuplot draws the learner's curves.png
# (EXTRA_PACKAGES="" for a smaller image without it).
ARG EXTRA_PACKAGES=gnuplot-nox
RUN apt-get -qq update \
 && DEBIAN_FRONTEND=noninteractive apt-get -qq install -y --no-install-recommends \
      libddsc0debian libprotobuf32 libbullet3.24 libspdlog1.10 libfmt9 libjemalloc2 \
      ${EXTRA_PACKAGES} > /dev/null \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/tools/swarm_learner /src/build/tools/swarm_actor /usr/local/bin/
COPY configs /opt/swarm/configs
COPY scenarios /opt/swarm/scenarios
COPY deploy/cyclonedds /opt/swarm/cyclonedds
COPY deploy/entrypoint.sh /usr/local/bin/swarm-entrypoint
# Run directories (checkpoints, metrics, status.json) go under /runs: mount a volume there
# (compose mounts its named volume on the learner's). No VOLUME line, which would give every
# actor an anonymous volume it never uses. CYCLONEDDS_URI: the entrypoint falls back to the
# compose network's configuration in the image when it is unset.
RUN mkdir /runs
WORKDIR /opt/swarm
ENTRYPOINT ["swarm-entrypoint"]
CMD ["actor"]
