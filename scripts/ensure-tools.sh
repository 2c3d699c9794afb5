#!/usr/bin/env bash
# Installs the system tools the build needs when they are missing, from Debian's packages:
# protoc (the Fabric Gateway client compiles Fabric's protobufs) and DejaVu Sans (the charts).
# Idempotent; does nothing when both are there.
set -euo pipefail
need=()
command -v protoc >/dev/null || need+=(protobuf-compiler)
[ -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] || need+=(fonts-dejavu-core)
[ ${#need[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
  echo "ensure-tools: missing ${need[*]}; install them (sudo apt-get install -y ${need[*]}) and run again" >&2
  exit 1
fi
echo "ensure-tools: installing ${need[*]}"
apt-get update -qq
apt-get install -y -qq "${need[@]}" >/dev/null
