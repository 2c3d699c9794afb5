#!/usr/bin/env bash
# The oracle daemon on fresh Raft networks (taken down afterwards): intents planned per second at
# 1, 4 and 16 rounds at once with stand-ins answering after 2 s (BatchTimeout 100ms), and
# SubmitIntent committed → PlanCommitted heard with the daemon's own stages, at BatchTimeout 2s
# (Fabric's sample value) and 100ms (this network's); then report mode beside committee mode
# (four daemons, one per provider: commit, reveal, finalize) at 100ms.
#   bash benchmarks/oracle-throughput.sh          -> benchmarks/results/oracle/throughput.md
set -euo pipefail
cd "$(dirname "$0")/.."
source benchmarks/lib.sh
bench_network release oracle-throughput oracle
bash fabric-network/network.sh up --batch-timeout 2s >/dev/null
slow=$("$bench" --latency-only --label "BatchTimeout 2s" | tail -n 1)
bash fabric-network/network.sh down >/dev/null
bash fabric-network/network.sh up >/dev/null
fast=$("$bench" --label "BatchTimeout 100ms")
modes=$("$bench" --committee)
{
  echo "# The oracle daemon on the live network"
  echo
  echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores, one run; the daemon (in process, as oracle1), four"
  echo "stand-in providers, peers, orderer and chaincode servers (--release) on this one machine; one Raft"
  echo "orderer, endorsement AND(FleetMSP.peer, UsersMSP.peer)."
  echo
  echo "Throughput: 32 SkillChain-RTD intents submitted at once, stand-ins answering after 2 s:"
  echo
  sed -n '1,/^$/p' <<<"$fast"
  echo "Latency: one intent at a time, stand-ins answering at once, concurrent_rounds 1:"
  echo
  sed -n '/^| network/,$p' <<<"$fast" | head -n 2
  echo "$slow"
  sed -n '/^| network/,$p' <<<"$fast" | tail -n +3
  echo
  echo "Report mode beside committee mode, BatchTimeout 100ms, one intent at a time, stand-ins answering at once"
  echo "(committee: quorum 3 of 4, 10 s to commit and to reveal; valid transactions counted by their events):"
  echo
  echo "$modes"
} >"$out/throughput.md"
cat "$out/throughput.md"
