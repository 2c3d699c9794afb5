#!/usr/bin/env bash
# Invoke-to-commit latency of a one-key write on the real network at Fabric's sample BatchTimeout
# (2s) and at the network's default (100ms), each on a fresh Raft network that is taken down
# afterwards, with the chaincode's own time from the peers' logs (TCP_NODELAY: ~1 ms, not ~40).
#   bash benchmarks/ledger-latency.sh [COUNT]       -> benchmarks/results/ledger/latency.md
set -euo pipefail
cd "$(dirname "$0")/.."
count=${1:-30}
source benchmarks/lib.sh
bench_network release ledger-latency ledger
rows=()
for bt in 2s 100ms; do
  bash fabric-network/network.sh up --batch-timeout "$bt" >/dev/null
  rows+=("$("$bench" --count "$count" --label "Raft, BatchTimeout $bt" \
    --connection "$SKILLCHAIN_NETWORK_DIR/crypto/users/users/user1/connection.json" \
    --peer-log "$SKILLCHAIN_NETWORK_DIR/logs/peer0.fleet.log" --peer-log "$SKILLCHAIN_NETWORK_DIR/logs/peer0.users.log")")
  bash fabric-network/network.sh down >/dev/null
done
{
  echo "# Invoke-to-commit latency of a one-key write (SubmitIntent), $count sequential calls"
  echo
  echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores; one run, both rows in it. Gateway client (skillchain-client),"
  echo "endorsement AND(FleetMSP.peer, UsersMSP.peer), one Raft orderer, chaincode servers built --release."
  echo
  echo "| network | calls | invoke→commit p50 / p95 / mean | chaincode time p50 / max (peer log) |"
  echo "|---|---|---|---|"
  printf '%s\n' "${rows[@]}"
} | tee "$out/latency.md"
