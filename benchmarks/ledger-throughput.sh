#!/usr/bin/env bash
# Throughput and latency of SubmitIntent, CompleteTask, SubmitPlan (report mode) and FinalizePlan
# (committee mode) through the Gateway at 1, 8 and 32 concurrent clients, each client its own
# user, beside the probe chaincode's rule-free one-key write in the same run,
# on a fresh Raft network (BatchTimeout 100ms) taken down afterwards, with where the chaincodes'
# time goes (their per-transaction log lines), and a check that the folded reputations equal a
# sequential replay of every round.
#   bash benchmarks/ledger-throughput.sh [CONCURRENCY,...]   -> benchmarks/results/ledger/throughput.md
set -euo pipefail
cd "$(dirname "$0")/.."
concurrency=${1:-1,8,32}
source benchmarks/lib.sh
bench_network release ledger-throughput ledger
bash fabric-network/network.sh up >/dev/null
# The baseline's chaincode, which up does not deploy (the system does not need it).
bash fabric-network/network.sh deploy probe >/dev/null
robots=$(tr ',' '\n' <<<"$concurrency" | sort -n | tail -n 1)
for n in $(seq 1 "$robots"); do
  bash fabric-network/network.sh enroll fleet "bench-$n" client "skillchain.role=robot,skillchain.robot=bench-$n" >/dev/null
  bash fabric-network/network.sh enroll users "bench-user-$n" client "skillchain.role=user" >/dev/null
done
settings="Measured $(date -u +%Y-%m-%d) on $(nproc) cores, one run, every row in it; clients, peers, orderer and chaincode servers on this one machine.
Network: one Raft orderer, BatchTimeout 100ms, MaxMessageCount 500, endorsement AND(FleetMSP.peer, UsersMSP.peer), a chaincode server per peer org, built --release; Gateway client skillchain-client (one connection per identity)."
"${CARGO_TARGET_DIR:-target}/release/ledger-throughput" --concurrency "$concurrency" --settings "$settings" >"$out/throughput.md.new"
mv "$out/throughput.md.new" "$out/throughput.md"
cat "$out/throughput.md"
