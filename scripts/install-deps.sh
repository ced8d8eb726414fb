#!/usr/bin/env bash
# Installs jamode's build and test dependencies from Debian's packages.
# Non-interactive and idempotent: when every package is present it does nothing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libsundials-dev libsuitesparse-dev libeigen3-dev
  libhdf5-dev hdf5-tools catch2 libcli11-dev
  libopenmpi-dev openmpi-bin
  clang libclang-rt-dev  # libFuzzer, for the fuzz target (JAMODE_FUZZ)
  python3 python3-numpy python3-h5py python3-matplotlib
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "installing: ${missing[*]}" >&2
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
