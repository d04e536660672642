#!/bin/sh
# Installs the system packages that bibo's tests use but do not need: Debian's
# assimp-testmodels ships two real CMU mocap clips (BVH/01_01.bvh, BVH/01_03.bvh) used by
# bibo_motion's BVH retargeting test. Idempotent: does nothing when already installed.
set -eu
if dpkg -s assimp-testmodels >/dev/null 2>&1; then
    exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    SUDO="sudo"
fi
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends assimp-testmodels
