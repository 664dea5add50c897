#!/usr/bin/env bash
# Installs the Debian packages this project needs that are missing (bookworm names).
# Usage: scripts/install_deps.sh [--python] [extra-package ...]
# Uses sudo only when not root. Installs nothing else, downloads nothing but Debian packages.
set -euo pipefail

# --python: the Python package's packages (docs/python.md), for Debian's /usr/bin/python3.
python_packages=(pybind11-dev python3-dev python3-numpy python3-distributed python3-tqdm python3-hypothesis
                 python3-pytest python3-matplotlib python3-pandas python3-cmaes)
extra=()
for a in "$@"; do
  if [ "$a" = --python ]; then extra+=("${python_packages[@]}"); else extra+=("$a"); fi
done

packages=(cmake g++ make libeigen3-dev libgtest-dev nlohmann-json3-dev libcli11-dev ${extra[@]+"${extra[@]}"})
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "install_deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
