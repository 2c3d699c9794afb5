# Where SmolLM2 and its llama.cpp server live, for the scripts that set them up and run them
# (sourced by setup-smollm2.sh and smollm2-server.sh): the cache folder, the venv, the model.
CACHE="${SKILLCHAIN_CACHE:-$HOME/.cache/skillchain}"
VENV="$CACHE/llama-cpp-venv"
MODEL_DIR="$CACHE/smollm2"
MODEL="$MODEL_DIR/SmolLM2-135M-Instruct.Q4_1.gguf"
