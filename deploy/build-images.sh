#!/usr/bin/env bash
# deploy/build-images.sh [DOCKER_BUILD_ARGS...]: builds the swarm image (deploy/Dockerfile) on a machine
# without a container registry. When the daemon has no debian:bookworm-slim, it makes one from
# Debian's packages (debootstrap --variant=minbase, trimmed like the official slim image, then
# `docker import`), so that the Dockerfile builds unchanged. Later runs reuse the base image
# and Docker's layer cache: only what changed is rebuilt.
# The build stage is tagged too (swarm:build), which keeps its cache from `docker image prune`.
# Settings (environment): SWARM_IMAGE (default swarm:latest), SWARM_NATIVE (ON: -march=native,
# for images that run on the CPU they were built on, the default here; OFF: any x86-64),
# DEBIAN_MIRROR (default http://deb.debian.org/debian), DEBIAN_SECURITY_MIRROR (default: the
# mirror's debian-security), EXTRA_PACKAGES (the Dockerfile's).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
image=${SWARM_IMAGE:-swarm:latest}
base=debian:bookworm-slim
mirror=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
security=${DEBIAN_SECURITY_MIRROR:-${mirror%/debian}/debian-security}
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"

docker info > /dev/null 2>&1 || { echo "build-images: no Docker daemon answers (docker info)" >&2; exit 1; }

rootfs=""
cleanup() { [ -z "$rootfs" ] || $sudo rm -rf "$rootfs" "$rootfs.log"; }
trap cleanup EXIT

make_base() {
  command -v debootstrap > /dev/null || {
    echo "build-images: installing debootstrap" >&2
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends debootstrap
  }
  local dir
  dir=$(mktemp -d /tmp/swarm-rootfs-XXXXXX)
  rootfs=$dir  # removed on every exit (cleanup)
  echo "build-images: no $base here; making it with debootstrap from $mirror" >&2
  $sudo debootstrap --variant=minbase bookworm "$dir" "$mirror" > "$dir.log" 2>&1 \
    || { tail -n 20 "$dir.log" >&2; exit 1; }
  # What the official image does to stay slim and quiet in containers: no documentation,
  # manual pages or translations (now or from later installs), apt lists and caches cleaned
  # after each install, no daemons started by package scripts.
  $sudo tee "$dir/etc/dpkg/dpkg.cfg.d/docker" > /dev/null <<'CFG'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/groff/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
path-exclude /usr/share/lintian/*
path-exclude /usr/share/linda/*
CFG
  $sudo tee "$dir/etc/apt/apt.conf.d/docker-clean" > /dev/null <<'CFG'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache ""; Dir::Cache::srcpkgcache "";
Acquire::Languages "none";
APT::AutoRemove::SuggestsImportant "false";
CFG
  printf '#!/bin/sh\nexit 101\n' | $sudo tee "$dir/usr/sbin/policy-rc.d" > /dev/null
  $sudo chmod 755 "$dir/usr/sbin/policy-rc.d"
  $sudo rm -f "$dir/etc/apt/sources.list"
  $sudo tee "$dir/etc/apt/sources.list.d/debian.sources" > /dev/null <<CFG
Types: deb
URIs: $mirror
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
CFG
  # Point-release and security updates, as in the official image (the chroot borrows this
  # host's resolver; Docker gives each container its own resolv.conf and hosts).
  $sudo cp /etc/resolv.conf "$dir/etc/resolv.conf"
  $sudo chroot "$dir" sh -c 'apt-get -qq update && DEBIAN_FRONTEND=noninteractive apt-get -qq -y upgrade > /dev/null' \
    || { echo "build-images: apt-get upgrade in the new base failed" >&2; exit 1; }
  $sudo rm -f "$dir/etc/resolv.conf" "$dir/etc/hostname"
  $sudo find "$dir/usr/share/doc" -mindepth 1 ! -name copyright ! -type d -delete
  $sudo find "$dir/usr/share/doc" -mindepth 1 -type d -empty -delete
  $sudo rm -rf "$dir"/usr/share/{man,groff,info,lintian,linda}/* "$dir"/usr/share/locale/* \
    "$dir"/var/lib/apt/lists/* "$dir"/var/cache/apt/*.bin "$dir"/var/cache/apt/archives/*.deb \
    "$dir"/var/log/* "$dir"/tmp/* "$dir"/root/.cache
  : | $sudo tee "$dir/etc/machine-id" > /dev/null  # each container gets its own
  $sudo tar --numeric-owner -C "$dir" -c . \
    | docker import --change 'CMD ["bash"]' --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
        --message "debootstrap --variant=minbase bookworm $mirror, slimmed (deploy/build-images.sh)" \
        - "$base" > /dev/null
  echo "build-images: made $base ($(docker image inspect -f '{{.Size}}' "$base" | awk '{printf "%.0f MB", $1 / 1e6}'))" >&2
}

if docker image inspect "$base" > /dev/null 2>&1; then
  echo "build-images: $base is here; no debootstrap needed" >&2
else
  make_base
fi

# BuildKit where the buildx plugin is installed; otherwise the classic builder (docker 23+
# refuses `docker build` with BuildKit and no buildx). Both cache every layer.
if docker buildx version > /dev/null 2>&1; then export DOCKER_BUILDKIT=1; else export DOCKER_BUILDKIT=0; fi
start=$SECONDS
# build_image TAG [ARGS...]: docker build of deploy/Dockerfile, without the classic builder's
# deprecation notice. --network host: the build's apt-get reaches whatever mirror (or proxy)
# this host reaches.
build_image() {
  local tag=$1 rc
  shift
  set +e
  docker build --network host -f "$here/Dockerfile" -t "$tag" \
    --build-arg SWARM_NATIVE="${SWARM_NATIVE:-ON}" \
    ${EXTRA_PACKAGES+--build-arg EXTRA_PACKAGES="$EXTRA_PACKAGES"} "$@" "$root" 2>&1 \
    | grep --line-buffered -v -e "^DEPRECATED: The legacy builder" -e "BuildKit is currently disabled" \
        -e "environment-variable\.$" -e "buildx component" -e "docs.docker.com/go/buildx"
  rc=${PIPESTATUS[0]}
  set -e
  [ "$rc" -eq 0 ] || { echo "build-images: docker build failed (status $rc)" >&2; exit "$rc"; }
}
# The build stage gets a tag of its own (${image%:*}:build), so that `docker image prune`
# does not take the compile's cache away; the second build reuses its layers.
build_image "${image%:*}:build" --target build "$@"
build_image "$image" "$@"
echo "build-images: $image built in $((SECONDS - start)) s," \
     "$(docker image inspect -f '{{.Size}}' "$image" | awk '{printf "%.0f MB", $1 / 1e6}')" >&2
