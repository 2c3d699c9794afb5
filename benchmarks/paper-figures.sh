#!/usr/bin/env bash
# Regenerates benchmarks/results/paper/: the figures of the paper's section IV (latency per
# provider, mean similarity to the ground truth per method, task 17's pairwise matrices, the
# reputation of each provider over the 30 tasks) as PNG and SVG, with their tables in
# README.md and the evaluator's console tables in eval.txt.
#
#   bash benchmarks/paper-figures.sh [TASKS_CSV]
#
# TASKS_CSV defaults to SkillChain-RTD's, wherever scripts/skillchain-rtd.sh finds (or fetches) it. The run
# is the paper's setup with simulated providers (seed 1): gpt-4o-mini, gemini-2.5-flash and
# mistral-large benign, claude-sonnet-4.5 adversarial ("Final Photography"), the same as
# `skillchain demo`, scored as the paper's oracle did: without the catalog's skill conditions
# (--no-conditions; the feasibility check's effect is in results/sweeps/). The SBERT model is
# fetched first (scripts/fetch-sbert-model.sh); the charts need DejaVu Sans (fonts-dejavu-core). Intermediate files go to out/paper/.
set -euo pipefail
cd "$(dirname "$0")/.."

TASKS="${1:-$(bash scripts/skillchain-rtd.sh)}"
SEED=1
WORK=out/paper
RESULTS=benchmarks/results/paper

[[ -f "$TASKS" ]] || { echo "paper-figures: no tasks file at $TASKS" >&2; exit 1; }
bash scripts/fetch-sbert-model.sh
cargo build --locked -q -p skillchain-cli
skillchain() { "${CARGO_TARGET_DIR:-target}/debug/skillchain" "$@"; }

# A fresh provider folder: eval reads every llm_*.csv in it.
rm -rf "$WORK/outputs"
skillchain simulate --tasks "$TASKS" --out "$WORK/outputs" --seed "$SEED" \
    --provider gpt-4o-mini=benign:error=0.05,latency=1900 \
    --provider gemini-2.5-flash=benign:error=0.05,latency=1600 \
    --provider mistral-large=benign:error=0.1,latency=2300 \
    --provider claude-sonnet-4.5=adversarial:latency=2100
mkdir -p "$RESULTS"
skillchain eval --tasks "$TASKS" --outputs "$WORK/outputs" --method all --no-conditions \
    --out "$WORK/eval" --plots "$RESULTS" --heatmap-task 17 | tee "$RESULTS/eval.txt"

grep -q '^| provider | lcs | tfidf | sbert | exact |$' "$RESULTS/README.md" || {
    echo "paper-figures: SBERT is missing from the figures (see the note above)" >&2
    exit 1
}
echo "paper-figures: figures and tables in $RESULTS/"
