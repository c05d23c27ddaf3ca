#!/usr/bin/env bash
# Installs what skyhaul's GPU path needs on a fresh Debian/Ubuntu machine without a GPU:
# Mesa's software Vulkan (lavapipe) and GL (llvmpipe) drivers. Needs root (or sudo) and
# network access to the distribution's package mirror; does nothing when they are present.
set -euo pipefail
pkgs=(mesa-vulkan-drivers libvulkan1 libegl1 libgl1-mesa-dri)
missing=()
for p in "${pkgs[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=""
  [[ $(id -u) -ne 0 ]] && sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
