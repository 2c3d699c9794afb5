#!/usr/bin/env bash
# Robots over VDA 5050 on a fresh Raft network (taken down afterwards): the first INTENTS
# SkillChain-RTD intents one at a time, run by the robot DApps with the simulated executor and then
# over VDA 5050 with vda-5050-lib virtual vehicles through Mosquitto (src/bin/vda5050_steps.rs).
#   bash benchmarks/vda5050-steps.sh [INTENTS]     -> benchmarks/results/vda5050/steps.md
set -euo pipefail
cd "$(dirname "$0")/.."
intents=${1:-5}
bash scripts/ensure-tools.sh build vda5050
SKILLCHAIN_RTD_TASKS=$(bash scripts/skillchain-rtd.sh)
export SKILLCHAIN_RTD_TASKS
npm ci --prefix tests/vda5050 --no-audit --no-fund --loglevel=error
# The DApps and the daemon run as the live tests run them (target/debug).
cargo build --locked -q -p skillchain-oracle -p skillchain-robot-dapp
source benchmarks/lib.sh
bench_network release vda5050-steps vda5050
bash fabric-network/network.sh up >/dev/null
table=$("$bench" --intents "$intents")
{
  echo "# Robots over VDA 5050 on the live network"
  echo
  echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores, one run; peers, orderer, chaincode servers, the daemon"
  echo "with its four stand-ins, four robot DApps (processes), Mosquitto and four vda-5050-lib virtual vehicles"
  echo "(Node) on this one machine; one Raft orderer. The first $intents SkillChain-RTD intents one at a time, with"
  echo "each executor in turn. \"Beyond its own time\": previous step committed → this step committed, less the"
  echo "step's own time (the vehicle's, from its first state under way to its last, or the simulated 50 ms)."
  echo
  echo "$table"
} >"$out/steps.md"
cat "$out/steps.md"
