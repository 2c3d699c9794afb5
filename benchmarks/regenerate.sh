#!/usr/bin/env bash
# Regenerates every figure and table under benchmarks/results/: the paper's figures
# (results/paper/) and the sweeps beyond the paper (results/sweeps/, with FINDINGS.md).
#
#   bash benchmarks/regenerate.sh [TASKS_CSV]
#
# TASKS_CSV defaults to SkillChain-RTD's, wherever scripts/skillchain-rtd.sh finds (or fetches) it.
set -euo pipefail
cd "$(dirname "$0")/.."
TASKS="${1:-$(bash scripts/skillchain-rtd.sh)}"
bash benchmarks/paper-figures.sh "$TASKS"
cargo run --release --locked -q -p skillchain-benchmarks --bin sweeps -- --tasks "$TASKS" --out benchmarks/results/sweeps
