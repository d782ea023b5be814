#!/usr/bin/env bash
# Installs the benchmarks' optional peers from Debian's packages (pagmo2 for popengine_experiments), after the
# core dependencies of scripts/install-deps.sh. Nothing in the core build or CI needs these.
# Idempotent: apt is not touched when nothing is missing.
set -euo pipefail

"$(dirname "$0")/install-deps.sh"

packages=(libpagmo-dev)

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
  echo "popengine: missing benchmark packages (${missing[*]}) and not root: run this script as root" >&2
  exit 1
fi

echo "popengine: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
