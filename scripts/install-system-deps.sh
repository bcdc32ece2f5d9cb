#!/usr/bin/env bash
# System packages from Debian: Graphviz's `dot` (the report's diagram drawing) and libtbb12 (the
# ECOS co-simulation host that the FMU tests load, via ecospy). Root on every machine of this
# project; only what is missing is installed.
#
# Another apt-get (unattended upgrades, a second checkout's `make`) may hold the dpkg lock: apt waits
# for it up to APT_LOCK_TIMEOUT seconds (default 600) instead of failing at once.
set -euo pipefail
need=()
command -v dot >/dev/null 2>&1 || need+=(graphviz)
ldconfig -p 2>/dev/null | grep -q 'libtbb.so.12' || need+=(libtbb12)
if [ ${#need[@]} -eq 0 ]; then
  echo "install-system-deps: graphviz and libtbb12 already present, nothing to install"
  exit 0
fi
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
timeout="${APT_LOCK_TIMEOUT:-600}"
lock=(-o "DPkg::Lock::Timeout=${timeout}")
echo "install-system-deps: installing ${need[*]} with apt-get (waits up to ${timeout} s for the dpkg/apt lock)"
echo "install-system-deps: apt-get update ..."
$SUDO apt-get "${lock[@]}" update -qq
echo "install-system-deps: apt-get install ${need[*]} ..."
# -q keeps one line per package (what is fetched, unpacked, set up) instead of apt's progress bars
DEBIAN_FRONTEND=noninteractive $SUDO apt-get "${lock[@]}" install -y -q "${need[@]}" \
  | grep -E '^(Get:|Unpacking|Setting up|E:|W:)' || true
for pkg in "${need[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed'; then
    echo "install-system-deps: error: package '$pkg' is not installed after apt-get install (see apt's messages above)" >&2
    exit 1
  fi
done
echo "install-system-deps: done (${need[*]})"
