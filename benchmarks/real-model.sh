#!/usr/bin/env bash
# A weak real LLM among simulated providers: SmolLM2-135M-Instruct (llama.cpp, offline) and three
# benign stand-ins answer the 30 SkillChain-RTD intents with the paper's prompt; the answers are
# collected with `skillchain collect` and evaluated with every method, figures included, into
# benchmarks/results/real-model/. Separate from regenerate.sh: it builds llama.cpp on first use
# (minutes) and the model's answers take a few seconds each.
#
#   bash benchmarks/real-model.sh [TASKS_CSV]
#   bash benchmarks/real-model.sh --structured [TASKS_CSV]
#
# --structured: SmolLM2 alone, without and with structured answers (the oracle's `structured`
# setting: no constraint, json_object, grammar; STRUCTURED_MODES picks), each without and with
# one feedback round (STRUCTURED_FEEDBACK=0,1), asked as the daemon asks by
# the oracle example structured_bench; valid / feasible / exactly right / latency per mode into
# benchmarks/results/real-model/structured.csv and the table printed (structured.md holds it).
set -euo pipefail
cd "$(dirname "$0")/.."
STRUCTURED=0
if [[ "${1:-}" == --structured ]]; then
  STRUCTURED=1
  shift
fi
TASKS="${1:-$(bash scripts/skillchain-rtd.sh)}"
PROMPT="$(cd "$(dirname "$TASKS")" && pwd)/PROMPT.txt"
WORK="$PWD/out/real-model"
RESULTS=benchmarks/results/real-model
SMOLLM2_PORT=8088
[[ -f "$TASKS" && -f "$PROMPT" ]] || { echo "real-model: need $TASKS and PROMPT.txt beside it" >&2; exit 1; }

bash scripts/setup-smollm2.sh
if [[ $STRUCTURED -eq 0 ]]; then
  bash scripts/fetch-sbert-model.sh
  cargo build --release --locked -q -p skillchain-cli -p skillchain-oracle
else
  cargo build --locked -q -p skillchain-oracle --example structured_bench
fi

rm -rf "$WORK" && mkdir -p "$WORK"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  bash scripts/smollm2-server.sh stop --port "$SMOLLM2_PORT" >/dev/null 2>&1 || true
}
trap cleanup EXIT

# One thread keeps the model's latency steady when the stand-ins share the cores.
bash scripts/smollm2-server.sh start --port "$SMOLLM2_PORT" --threads 1
if [[ $STRUCTURED -eq 1 ]]; then
  # The paper's ground truths have at most 20 steps: the plan limit a fleet admin would set
  # (planner SetPlanLimit), which bounds what the schema and the grammar admit, so that a whole
  # plan fits in max_tokens = 256.
  cargo run --locked -q -p skillchain-oracle --example structured_bench -- \
    --url "http://127.0.0.1:$SMOLLM2_PORT/v1" --tasks "$TASKS" --template "$PROMPT" \
    --modes "${STRUCTURED_MODES:-none,json_object,grammar}" --feedback "${STRUCTURED_FEEDBACK:-0,1}" \
    --max-tokens 256 --max-plan-steps 20 \
    --csv "$RESULTS/structured.csv" 2> "$WORK/structured.log" | tee "$WORK/structured-table.md"
  echo "real-model: per-answer rows in $RESULTS/structured.csv, the table in $WORK/structured-table.md"
  exit 0
fi
config="$WORK/oracle.toml"
cat > "$config" <<TOML
# Written by benchmarks/real-model.sh; only the providers matter to \`skillchain collect\`.
channel = "skillchain"
connection_file = "unused.json"
checkpoint_file = "unused.checkpoint"
round_deadline_ms = 120000
[[providers]]
name = "smollm2"
base_url = "http://127.0.0.1:$SMOLLM2_PORT/v1"
model = "SmolLM2-135M-Instruct"
temperature = 1.0
max_tokens = 256
timeout_ms = 110000
max_retries = 0
prompt_template = "$PROMPT"
TOML
port=8711
for spec in gpt=benign:error=0.05 gemini=benign:error=0.05 mistral=benign:error=0.1; do
  name="${spec%%=*}"
  target/release/skillchain-oracle stand-in --listen "127.0.0.1:$port" --name "$name" --seed 1 \
    --persona "${spec#*=}" --tasks "$TASKS" > "$WORK/stand-in-$name.log" 2>&1 &
  pids+=("$!")
  cat >> "$config" <<TOML
[[providers]]
name = "$name"
base_url = "http://127.0.0.1:$port/v1"
model = "stand-in (simulated)"
prompt_template = "$PROMPT"
TOML
  port=$((port + 1))
done
sleep 1

target/release/skillchain collect --config "$config" --tasks "$TASKS" --out "$WORK/outputs"
target/release/skillchain eval --tasks "$TASKS" --outputs "$WORK/outputs" --method all \
  --out "$WORK/eval" --plots "$RESULTS" | tee "$WORK/eval.txt"
cp "$WORK/eval.txt" "$RESULTS/eval.txt"
cp "$WORK/outputs/llm_smollm2.csv" "$RESULTS/llm_smollm2.csv"
echo "real-model: results in $RESULTS"
