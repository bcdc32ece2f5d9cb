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
# apt 2.6's update does not wait for the lists lock (DPkg::Lock::Timeout covers the dpkg locks only):
# retry while another apt-get holds it, up to the same deadline
deadline=$(( $(date +%s) + timeout ))
said=""
until out=$($SUDO apt-get "${lock[@]}" update -qq 2>&1); do
  if grep -q "Could not get lock" <<<"$out" && [ "$(date +%s)" -lt "$deadline" ]; then
    [ -n "$said" ] || echo "install-system-deps: another apt-get holds the package lists lock; waiting (up to ${timeout} s) ..."
    said=1
    sleep 5
  else
    printf '%s\n' "$out" >&2
    echo "install-system-deps: error: apt-get update failed (its messages above)" >&2
    exit 1
  fi
done
[ -z "$out" ] || printf '%s\n' "$out"
echo "install-system-deps: apt-get install ${need[*]} ..."
# apt says that it waits only when it is done (its output to a pipe is buffered): say it now
if python3 - 2>/dev/null <<'PY'
import fcntl, os, sys
fd = os.open("/var/lib/dpkg/lock-frontend", os.O_RDWR)
try:
    fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
except OSError:
    sys.exit(0)  # held by another process
fcntl.lockf(fd, fcntl.LOCK_UN)
sys.exit(1)
PY
then
  echo "install-system-deps: another apt-get/dpkg holds /var/lib/dpkg/lock-frontend; waiting for it (up to ${timeout} s) ..."
fi
# -q keeps one line per package (what is fetched, unpacked, set up) instead of apt's progress bars; apt
# rewrites its "Waiting for cache lock" line in place: one line of it is enough
DEBIAN_FRONTEND=noninteractive $SUDO apt-get "${lock[@]}" install -y -q "${need[@]}" \
  | awk -v RS='[\r\n]+' '/^(Get:|Unpacking|Setting up|E:|W:|Waiting for cache lock)/ && $0 != last { print; fflush(); last = $0 }' \
  || true
for pkg in "${need[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed'; then
    echo "install-system-deps: error: package '$pkg' is not installed after apt-get install (see apt's messages above)" >&2
    exit 1
  fi
done
echo "install-system-deps: done (${need[*]})"
