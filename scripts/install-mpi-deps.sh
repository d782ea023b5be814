#!/usr/bin/env bash
# Installs OpenMPI from Debian's packages for the MPI island exchange (host/mpi; README "Islands across machines
# (MPI)"), after the core dependencies of scripts/install-deps.sh. The core build and CI do not need it: CMake
# builds the exchange and its tests only when it finds MPI.
# Idempotent: apt is not touched when nothing is missing.
set -euo pipefail

"$(dirname "$0")/install-deps.sh"

packages=(libopenmpi-dev openmpi-bin)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    exec sudo "$0" "$@"
  fi
  echo "popengine: missing MPI packages (${missing[*]}) and not root: run this script as root" >&2
  exit 1
fi

echo "popengine: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
