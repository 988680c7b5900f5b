#!/usr/bin/env bash
# Install the Debian packages the project needs, only when one is missing.
# Quick (dpkg-query only) when everything is there; apt-get update first otherwise;
# sudo when not root.
set -euo pipefail
# make: the README's commands (present on most systems, not in a minimal Debian root).
packages=(make freecad python3-numpy python3-scipy python3-serial python3-matplotlib
          python3-pytest python3-pytest-xdist python3-hypothesis python3-mpmath xvfb xauth
          cmake build-essential)  # these two build grblHAL's simulator, a test peer
missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "Installing Debian packages: ${missing[*]}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q "${missing[@]}"
