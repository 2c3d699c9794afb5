#!/usr/bin/env bash
# Installs the system tools the build and the tests need when they are missing, from Debian's
# packages: protoc (the Fabric Gateway client compiles Fabric's protobufs), DejaVu Sans (the
# charts), headless Chromium with its WebDriver (the console's browser test,
# tests/live/tests/console.rs), and Mosquitto and Node.js with npm (the VDA 5050 broker and
# virtual vehicles, tests/vda5050). Idempotent; does nothing when all are there.
set -euo pipefail
need=()
command -v protoc >/dev/null || need+=(protobuf-compiler)
[ -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] || need+=(fonts-dejavu-core)
command -v chromium >/dev/null || need+=(chromium)
command -v chromedriver >/dev/null || need+=(chromium-driver)
command -v mosquitto >/dev/null || need+=(mosquitto)
command -v npm >/dev/null || need+=(npm)
[ ${#need[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
  echo "ensure-tools: missing ${need[*]}; install them (sudo apt-get install -y ${need[*]}) and run again" >&2
  exit 1
fi
echo "ensure-tools: installing ${need[*]}"
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
