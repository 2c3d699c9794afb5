#!/usr/bin/env bash
# The whole pipeline across hosts through WAN latency: a fresh network on hosts with Toxiproxy on
# every link between them (`network.sh up --hosts --links toxiproxy`; Raft, then four SmartBFT
# orderers on four hosts), the daemon on the oracle's host and the DApps on the fleet's; for each
# one-way latency 0, 10, 25, 50, 100 ms on every link: SubmitIntent committed → PlanCommitted
# heard and step to step (src/bin/hosts_latency.rs). Root (namespaces); run it under the
# machine's network lock if others share it:
#   flock /tmp/skillchain-network.lock bash benchmarks/hosts-latency.sh [INTENTS] [raft|bft|both]
#                                                    -> benchmarks/results/hosts/latency.md (.png, .svg)
# Dev builds throughout (the tests' own; the network's chaincode servers too), as on CI.
set -euo pipefail
cd "$(dirname "$0")/.."
intents=${1:-5}
modes=${2:-both}
[ "$modes" = both ] && modes="raft bft"
export SKILLCHAIN_CARGO_PROFILE=dev
SKILLCHAIN_RTD_TASKS=$(bash scripts/skillchain-rtd.sh)
export SKILLCHAIN_RTD_TASKS
cargo build --locked -q -p skillchain-oracle -p skillchain-robot-dapp -p skillchain-cli -p skillchain-chaincode --bins
source benchmarks/lib.sh
bench_network debug hosts-latency hosts
table=""
for mode in $modes; do
  flags=(--hosts --links toxiproxy)
  [ "$mode" = bft ] && flags+=(--bft)
  bash fabric-network/network.sh up "${flags[@]}" >/dev/null
  # (The table's lines only: network.sh link says what it set.)
  rows=$(bash fabric-network/network.sh exec -- "$bench" --intents "$intents" --label "$mode" | grep '^|')
  table+=$(if [ -z "$table" ]; then echo "$rows"; else tail -n +3 <<<"$rows"; fi)$'\n'
  bash fabric-network/network.sh down >/dev/null
done
{
  echo "# The pipeline across hosts through WAN latency"
  echo
  echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores, one run. Every org on its own host (a network namespace;"
  echo "\`network.sh up --hosts --links toxiproxy\`), every connection between hosts through Toxiproxy v2.11.0 with the"
  echo "latency below on both streams (one-way; a round trip is twice it); the oracle daemon and four stand-in providers"
  echo "(answering at once) on the oracle's host, four robot DApps (50 ms a step) on the fleet's, user1 outside every"
  echo "host. Endorsement AND(FleetMSP.peer, UsersMSP.peer), BatchTimeout 100ms; dev builds. $intents SkillChain-RTD"
  echo "intents per row, one at a time."
  echo
  echo "$table"
  echo "![The pipeline across hosts: both measures against the latency](latency.png)"
} >"$out/latency.md"
"$bench" --plot "$out/latency.md"
cat "$out/latency.md"
