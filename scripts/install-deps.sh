#!/usr/bin/env bash
# Installs popengine's dependencies from Debian's packages: the core build and tests always, and the optional
# groups named as arguments:
#   mpi     OpenMPI, for islands across MPI ranks (host/mpi) and their tests; scripts/build.sh asks for it
#   bench   pagmo2, the benchmarks' peer (scripts/bench.sh asks for it)
# Idempotent: packages already present are not fetched again, and apt is not touched when nothing is missing.
set -euo pipefail

packages=(
  cmake g++ make pkg-config
  libvulkan-dev vulkan-tools mesa-vulkan-drivers vulkan-validationlayers
  glslang-tools libglm-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-pytest
)
for group in "$@"; do
  case "$group" in
    mpi) packages+=(libopenmpi-dev openmpi-bin) ;;
    bench) packages+=(libpagmo-dev python3-numpy) ;;
    *) echo "popengine: unknown dependency group '$group' (expected mpi or bench)" >&2; exit 2 ;;
  esac
done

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
  echo "popengine: missing packages (${missing[*]}) and not root: run this script as root" >&2
  exit 1
fi

echo "popengine: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
