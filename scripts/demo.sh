#!/usr/bin/env bash
# The README's first command: the offline demo on the embedded defaults. Installs what the build
# needs, fetches the SBERT model, then runs `skillchain demo` on SkillChain-RTD (results in out/demo/).
#
#   bash scripts/demo.sh [TASKS_CSV]
set -euo pipefail
cd "$(dirname "$0")/.."
TASKS="${1:-${SKILLCHAIN_RTD_TASKS:-../shared/skillchain-rtd/tasks.csv}}"
bash scripts/ensure-tools.sh
bash scripts/fetch-sbert-model.sh
cargo run --release --locked -q -p skillchain-cli -- demo --tasks "$TASKS"
