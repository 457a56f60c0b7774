#!/usr/bin/env bash
# System packages tracking-zoo needs on Debian 12 (bookworm) and 13 (trixie).
# As root it installs what is missing; otherwise it prints the exact command and exits 1.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"

missing=()
dpkg -s libusb-1.0-0 >/dev/null 2>&1 || missing+=(libusb-1.0-0)   # open3d imports libusb
if [ ${#missing[@]} -gt 0 ]; then
  cmd="apt-get update -q && apt-get install -y -q ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    echo "tracking-zoo needs system packages. Run as root:" >&2
    echo "  $cmd" >&2
    exit 1
  fi
  echo "installing system packages: ${missing[*]}" >&2
  apt-get install -y -q "${missing[@]}" >/dev/null 2>&1 || { apt-get update -q >/dev/null && apt-get install -y -q "${missing[@]}" >/dev/null; }
fi

# SAPIEN rendering on the CPU needs a recent Mesa lavapipe (the executor's part).
if [ -x "$here/setup_system_sim.sh" ]; then
  "$here/setup_system_sim.sh"
fi
