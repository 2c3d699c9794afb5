#!/usr/bin/env bash
# Installs the system tools a purpose needs when they are missing, from Debian's packages, so
# that each command installs only what it uses:
#   build     protoc (the Fabric Gateway client compiles Fabric's protobufs) and DejaVu Sans (the
#             charts): what `cargo build` and the demo need
#   vda5050   Mosquitto and Node.js with npm: the VDA 5050 broker and virtual vehicles
#             (tests/vda5050, `skillchain demo --robots vda5050`)
#   browser   headless Chromium with its WebDriver: the console's browser test
#             (tests/live/tests/console.rs)
#   all       all of them (the default): the test command and CI
# Idempotent; does nothing when all are there.
#
#   bash scripts/ensure-tools.sh [build|vda5050|browser|all]...
set -euo pipefail
[ $# -gt 0 ] || set -- all
need=()
want() { command -v "$1" >/dev/null || need+=("$2"); }
for purpose in "$@"; do
  case $purpose in
    build|all)
      want protoc protobuf-compiler
      [ -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] || need+=(fonts-dejavu-core) ;;&
    vda5050|all) want mosquitto mosquitto; want npm npm ;;&
    browser|all) want chromium chromium; want chromedriver chromium-driver ;;
    build|vda5050) ;;
    *) echo "ensure-tools: unknown purpose '$purpose'; give build, vda5050, browser or all" >&2; exit 2 ;;
  esac
done
[ ${#need[@]} -eq 0 ] && exit 0
# One package once, in the order asked.
mapfile -t need < <(printf '%s\n' "${need[@]}" | awk '!seen[$0]++')
if [ "$(id -u)" -ne 0 ]; then
  echo "ensure-tools: missing ${need[*]}; install them (sudo apt-get install -y ${need[*]}) and run again" >&2
  exit 1
fi
echo "ensure-tools: installing ${need[*]}"
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
