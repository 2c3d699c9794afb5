#!/usr/bin/env bash
# Regenerates every figure and table under benchmarks/results/: the paper's figures
# (results/paper/) and the sweeps beyond the paper (results/sweeps/, with FINDINGS.md).
#
#   bash benchmarks/regenerate.sh [TASKS_CSV]
#
# TASKS_CSV defaults to $SKILLCHAIN_RTD_TASKS, else ../shared/skillchain-rtd/tasks.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
TASKS="${1:-${SKILLCHAIN_RTD_TASKS:-../shared/skillchain-rtd/tasks.csv}}"
bash benchmarks/paper-figures.sh "$TASKS"
cargo run --release --locked -q -p skillchain-benchmarks --bin sweeps -- --tasks "$TASKS" --out benchmarks/results/sweeps
