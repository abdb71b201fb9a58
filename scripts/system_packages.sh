#!/usr/bin/env bash
# Make sure the system packages the windowed tests need are present: a virtual X server
# (Xvfb), Mesa's software OpenGL (llvmpipe) and xdotool. Installs them with apt-get when
# running as root on Debian/Ubuntu; otherwise says exactly what to install.
set -euo pipefail
packages=(xvfb xauth libgl1 libglx-mesa0 libgl1-mesa-dri libglu1-mesa xdotool)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if ! command -v apt-get >/dev/null; then
  echo "Missing system packages for the windowed tests: ${missing[*]} (no apt-get here: install their equivalents)." >&2
  exit 2
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "Missing system packages for the windowed tests: ${missing[*]}" >&2
  echo "Install them with: sudo apt-get install -y ${missing[*]}" >&2
  exit 2
fi
echo "Installing system packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
