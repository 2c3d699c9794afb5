#!/usr/bin/env bash
# The README's first command: SkillChain live on the embedded defaults. Installs what the build
# needs, builds Fabric v3.1.5 (cached in ~/.cache/skillchain after the first time), then runs
# `skillchain demo`: a local Fabric network, four stand-in providers (simulated, not LLMs), the
# oracle daemon and the robot DApps; the 30 SkillChain-RTD intents planned and executed to the end,
# tables on the terminal, a report in out/demo/live/; everything it started is stopped at the end.
#
#   bash scripts/demo.sh [TASKS_CSV] [-- more skillchain demo options, e.g. --keep, --intent TEXT, --offline]
set -euo pipefail
cd "$(dirname "$0")/.."
# The tasks: TASKS_CSV, else SkillChain-RTD's wherever scripts/skillchain-rtd.sh finds (or fetches) it.
TASKS=
if [ $# -gt 0 ] && [ "$1" != -- ]; then TASKS=$1; shift; fi
[ -n "$TASKS" ] || TASKS=$(bash scripts/skillchain-rtd.sh)
[ "${1:-}" = -- ] && shift
bash scripts/ensure-tools.sh
bash scripts/fetch-sbert-model.sh
echo "building skillchain (cargo build --release; a few minutes the first time)"
# Not -q: on a terminal cargo shows its progress bar, so a first build is never a silent wait.
cargo build --release --locked -p skillchain-cli -p skillchain-chaincode
export SKILLCHAIN_CARGO_PROFILE=release
exec "${CARGO_TARGET_DIR:-target}/release/skillchain" demo --tasks "$TASKS" "$@"
