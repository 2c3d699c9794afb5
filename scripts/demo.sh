#!/usr/bin/env bash
# The README's first command: SkillChain live on the embedded defaults. Installs what the demo
# needs (only that: protoc and a font; Mosquitto and npm with --robots vda5050; the SBERT model
# with --offline), builds the programs once (network.sh build) and Fabric v3.1.5 beside them
# (cached in ~/.cache/skillchain after the first time), then runs `skillchain demo`: a local Fabric
# network, four stand-in providers (simulated, not LLMs), the oracle daemons and the robot
# DApps; the 30 SkillChain-RTD intents planned and executed to the end, tables on the terminal,
# a report in out/demo/live/ with how long each step took; everything it started is stopped at
# the end.
#
#   bash scripts/demo.sh [TASKS_CSV] [-- more skillchain demo options, e.g. --keep, --intent TEXT, --offline]
set -euo pipefail
cd "$(dirname "$0")/.."
steps=() t=$SECONDS
# The tasks: TASKS_CSV, else SkillChain-RTD's wherever scripts/skillchain-rtd.sh finds (or fetches) it.
TASKS=
if [ $# -gt 0 ] && [ "$1" != -- ]; then TASKS=$1; shift; fi
[ -n "$TASKS" ] || TASKS=$(bash scripts/skillchain-rtd.sh)
[ "${1:-}" = -- ] && shift
purposes=(build)
[[ " $* " == *" --robots vda5050 "* ]] && purposes+=(vda5050)
bash scripts/ensure-tools.sh "${purposes[@]}"
# SBERT is one of the offline evaluator's methods; the live demo does not use it.
[[ " $* " == *" --offline "* ]] && bash scripts/fetch-sbert-model.sh
steps+=("tools=$((SECONDS - t))") t=$SECONDS
# Fabric (Go) builds beside the programs (Rust): each waits on downloads or a single core often
# enough that together they take little more than the Rust build alone. The demo's own
# install.sh then finds it built.
mkdir -p out/demo
fabric=
if [[ " $* " != *" --offline "* ]]; then
  bash fabric-network/install.sh --without-toxiproxy >out/demo/install.log 2>&1 &
  fabric=$!
  trap 'kill "$fabric" 2>/dev/null || true' EXIT
fi
echo "building skillchain, the chaincode servers, the daemon and the DApp (release), and Fabric v3.1.5 beside them (out/demo/install.log); a few minutes the first time"
[ -n "$fabric" ] || echo "(offline: skillchain alone, with SBERT)"
# Not quiet: on a terminal cargo shows its progress bar, so a first build is never a silent wait.
export SKILLCHAIN_CARGO_PROFILE=release
if [ -z "$fabric" ]; then
  # Offline: the evaluator, SBERT among its methods; nothing of the network.
  cargo build --release --locked -p skillchain-cli --features sbert
else
  bash fabric-network/network.sh build
fi
[ -z "$fabric" ] || wait "$fabric" || { tail -n 12 out/demo/install.log >&2; echo "demo.sh: Fabric did not build (out/demo/install.log)" >&2; exit 1; }
trap - EXIT
steps+=("build=$((SECONDS - t))")
export SKILLCHAIN_DEMO_STEPS="${steps[*]}"
exec "${CARGO_TARGET_DIR:-target}/release/skillchain" demo --tasks "$TASKS" "$@"
