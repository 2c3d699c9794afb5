#!/usr/bin/env bash
# Another user's intents beside one requester's flood (issue #32 item 5), on a fresh Raft network
# (taken down afterwards): user2 submits 20 intents one at a time, SubmitIntent committed →
# PlanCommitted heard, first on a quiet channel, then while bench-flooder submits 500 intents
# through 16 clients; the requester quota's defaults hold (50 PENDING requests, 50 RUNNING jobs).
# One daemon (oracle1, 4 rounds at once) with stand-ins answering at once; no robot DApps run,
# so the flood's jobs stay RUNNING and its quota of jobs fills.
#   bash benchmarks/flood-latency.sh          -> benchmarks/results/oracle/flood.md
set -euo pipefail
cd "$(dirname "$0")/.."
source benchmarks/lib.sh
bench_network release oracle-throughput oracle
bash fabric-network/network.sh up >/dev/null
table=$("$bench" --flood 500 --latency-intents 20)
{
  echo "# Another user beside a flood"
  echo
  echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores, one run (benchmarks/flood-latency.sh): user2's"
  echo "intents one at a time on a quiet channel, then while one requester submits 500 intents"
  echo "through 16 clients; the quota's defaults (50 PENDING requests, 50 RUNNING jobs a requester)."
  echo "One oracle daemon (4 rounds at once), stand-ins answering at once, no robot DApps."
  echo
  echo "$table"
} >"$out/flood.md"
cat "$out/flood.md"
