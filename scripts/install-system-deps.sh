#!/usr/bin/env bash
# System packages the report needs (Graphviz's `dot` for the diagram drawing). Root on every
# machine of this project; skipped when already present.
set -euo pipefail
if ! command -v dot >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq graphviz >/dev/null
fi
