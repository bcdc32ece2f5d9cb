#!/usr/bin/env bash
# System packages from Debian: Graphviz's `dot` (the report's diagram drawing) and libtbb12 (the
# ECOS co-simulation host that the FMU tests load, via ecospy). Root on every machine of this
# project; only what is missing is installed.
set -euo pipefail
need=()
command -v dot >/dev/null 2>&1 || need+=(graphviz)
ldconfig -p 2>/dev/null | grep -q 'libtbb.so.12' || need+=(libtbb12)
if [ ${#need[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi
