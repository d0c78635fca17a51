#!/usr/bin/env bash
# The Debian libraries MuJoCo's headless rendering needs (EGL, with OSMesa as the other
# backend) and a virtual X display for the `human` render mode's test (xvfb, xauth): installed with apt-get when missing and running as root, else named.
set -euo pipefail
missing=()
for pkg in libegl1 libgl1-mesa-dri libosmesa6 xvfb xauth; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
[ "${#missing[@]}" -eq 0 ] && exit 0
if [ "$(id -u)" -eq 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
else
    echo "missing system packages for headless rendering: ${missing[*]} (sudo apt-get install them)" >&2
fi
