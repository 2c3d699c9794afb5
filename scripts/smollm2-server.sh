#!/usr/bin/env bash
# Runs SmolLM2-135M-Instruct behind llama.cpp's OpenAI-compatible server (llama-cpp-python),
# as set up by scripts/setup-smollm2.sh. See docs/smollm2.md.
#
#   scripts/smollm2-server.sh start  [--port 8088] [options]   start in the background, wait until it answers
#   scripts/smollm2-server.sh stop   [--port 8088]             stop the server this script started on that port
#   scripts/smollm2-server.sh status [--port 8088]             say what runs (every port when --port is not given)
#
# Options for start:
#   --port N        port on 127.0.0.1 (default $SMOLLM2_PORT or 8088)
#   --n_ctx N       context window in tokens (default 2048; the paper's prompt is ~1,000 tokens)
#   --threads N     CPU threads for inference (default: nproc; 1 gives steadier latency when
#                   other processes share the cores, see docs/smollm2.md)
#   --timeout S     seconds to wait for the server to answer (default 120)
#   --model PATH    another GGUF file (default: the SmolLM2 file of setup-smollm2.sh)
#   --chat_format F llama-cpp-python chat format (default chatml, what SmolLM2-Instruct is trained
#                   on); "gguf" uses the template inside the GGUF file instead (ChatML plus a
#                   default "You are a helpful AI assistant named SmolLM" system message)
#
# Then: base URL http://127.0.0.1:PORT/v1, model "SmolLM2-135M-Instruct", no API key.
# The PID file and the log are under ${SKILLCHAIN_CACHE:-$HOME/.cache/skillchain}/run/.
# `stop` signals only the PID in that file, and only when that process is this server.
set -euo pipefail

say() { echo "smollm2-server: $*"; }
die() { echo "smollm2-server: error: $*" >&2; exit 1; }

source "$(dirname "$0")/smollm2-paths.sh"
RUN_DIR="$CACHE/run"
ALIAS="SmolLM2-135M-Instruct"
PORT="${SMOLLM2_PORT:-8088}"
PORT_GIVEN=0
N_CTX=2048
THREADS="$(nproc 2>/dev/null || echo 2)"
TIMEOUT=120
CHAT_FORMAT=chatml

usage() {
    sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'
    exit "${1:-2}"
}

[[ $# -ge 1 ]] || usage
case "$1" in -h | --help | help) usage 0 ;; esac
CMD="$1"
shift
while [[ $# -gt 0 ]]; do
    case "$1" in
        --port) PORT="${2:?--port needs a value}"; PORT_GIVEN=1; shift 2 ;;
        --port=*) PORT="${1#*=}"; PORT_GIVEN=1; shift ;;
        --n_ctx | --n-ctx) N_CTX="${2:?--n_ctx needs a value}"; shift 2 ;;
        --threads) THREADS="${2:?--threads needs a value}"; shift 2 ;;
        --timeout) TIMEOUT="${2:?--timeout needs a value}"; shift 2 ;;
        --model) MODEL="${2:?--model needs a value}"; shift 2 ;;
        --chat_format | --chat-format) CHAT_FORMAT="${2:?--chat_format needs a value}"; shift 2 ;;
        -h | --help) usage 0 ;;
        *) die "unknown argument '$1' (see --help)" ;;
    esac
done
[[ "$PORT" =~ ^[0-9]+$ ]] && ((PORT > 0 && PORT < 65536)) || die "--port must be a port number, not '$PORT'"
for v in N_CTX THREADS TIMEOUT; do
    [[ "${!v}" =~ ^[0-9]+$ ]] || die "--$(tr 'A-Z' 'a-z' <<<"$v") must be a whole number, not '${!v}'"
done

pid_file() { echo "$RUN_DIR/smollm2-$1.pid"; }
log_file() { echo "$RUN_DIR/smollm2-$1.log"; }
url() { echo "http://127.0.0.1:$1/v1"; }

# The PID recorded for a port, when that process still runs and is a llama_cpp.server.
live_pid() {
    local f pid
    f="$(pid_file "$1")"
    [[ -f "$f" ]] || return 1
    pid="$(cat "$f")"
    [[ "$pid" =~ ^[0-9]+$ ]] || return 1
    kill -0 "$pid" 2>/dev/null || return 1
    tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -q 'llama_cpp.server' || return 1
    echo "$pid"
}

answers() { curl -fsS --max-time 3 "$(url "$1")/models" >/dev/null 2>&1; }

status_one() {
    local port="$1" pid
    if pid="$(live_pid "$port")"; then
        if answers "$port"; then
            say "running on port $port (PID $pid), answering at $(url "$port"), model $ALIAS; log $(log_file "$port")"
        else
            say "PID $pid is up on port $port but does not answer $(url "$port")/models yet (still loading?); log $(log_file "$port")"
        fi
        return 0
    fi
    if [[ -f "$(pid_file "$port")" ]]; then
        say "not running on port $port (stale PID file $(pid_file "$port") removed)"
        rm -f "$(pid_file "$port")"
    else
        say "not running on port $port"
    fi
    return 3
}

case "$CMD" in
start)
    [[ -x "$VENV/bin/python" ]] || die "no venv at $VENV: run scripts/setup-smollm2.sh first"
    "$VENV/bin/python" -c 'import llama_cpp.server.app' >/dev/null 2>&1 ||
        die "llama_cpp.server does not import in $VENV: run scripts/setup-smollm2.sh"
    [[ -s "$MODEL" ]] || die "no model at $MODEL: run scripts/setup-smollm2.sh first"
    command -v curl >/dev/null 2>&1 || die "needs curl to check that the server answers"
    if pid="$(live_pid "$PORT")"; then
        answers "$PORT" || die "PID $pid (started before) is on port $PORT but does not answer; stop it first"
        say "already running on port $PORT (PID $pid), answering at $(url "$PORT")"
        exit 0
    fi
    if answers "$PORT"; then
        die "port $PORT already answers /v1/models, but not from a server this script started; pick another --port"
    fi
    mkdir -p "$RUN_DIR"
    LOG="$(log_file "$PORT")"
    # SmolLM2-Instruct is trained on the ChatML format (<|im_start|>role ... <|im_end|>), which is
    # also what the chat template inside its GGUF writes; chatml keeps the prompt to what the
    # messages say (the GGUF template adds a default "You are a helpful AI assistant named
    # SmolLM, trained by Hugging Face" system message when there is none).
    FORMAT_ARGS=(--chat_format "$CHAT_FORMAT")
    [[ "$CHAT_FORMAT" == gguf ]] && FORMAT_ARGS=()
    say "starting llama.cpp's server on 127.0.0.1:$PORT with $(basename "$MODEL") (n_ctx $N_CTX, $THREADS threads, chat format $CHAT_FORMAT)"
    # setsid: its own session, so a terminal's Ctrl-C or hang-up does not reach it; as the shell's
    # background child it is no group leader, so setsid execs in place and $! is the server itself.
    setsid "$VENV/bin/python" -m llama_cpp.server \
        --model "$MODEL" --model_alias "$ALIAS" \
        --host 127.0.0.1 --port "$PORT" \
        "${FORMAT_ARGS[@]}" --n_ctx "$N_CTX" \
        --n_threads "$THREADS" --n_threads_batch "$THREADS" \
        </dev/null >"$LOG" 2>&1 &
    pid=$!
    echo "$pid" >"$(pid_file "$PORT")"
    start=$(date +%s)
    while true; do
        if ! kill -0 "$pid" 2>/dev/null; then
            rm -f "$(pid_file "$PORT")"
            echo "smollm2-server: the last lines of $LOG:" >&2
            tail -n 25 "$LOG" >&2
            die "the server (PID $pid) exited during start-up"
        fi
        if answers "$PORT"; then
            say "up after $(($(date +%s) - start)) s: PID $pid, $(url "$PORT"), model $ALIAS, no API key; log $LOG"
            exit 0
        fi
        if (($(date +%s) - start >= TIMEOUT)); then
            echo "smollm2-server: the last lines of $LOG:" >&2
            tail -n 25 "$LOG" >&2
            kill "$pid" 2>/dev/null || true
            rm -f "$(pid_file "$PORT")"
            die "no answer from $(url "$PORT")/models within $TIMEOUT s; stopped PID $pid"
        fi
        sleep 1
    done
    ;;
stop)
    if ! pid="$(live_pid "$PORT")"; then
        [[ -f "$(pid_file "$PORT")" ]] && rm -f "$(pid_file "$PORT")" && say "removed a stale PID file for port $PORT"
        say "not running on port $PORT, nothing to stop"
        exit 0
    fi
    say "stopping PID $pid (port $PORT)"
    kill -TERM "$pid"
    for _ in $(seq 1 20); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.5
    done
    if kill -0 "$pid" 2>/dev/null; then
        say "PID $pid still runs after 10 s, sending SIGKILL"
        kill -KILL "$pid" 2>/dev/null || true
    fi
    rm -f "$(pid_file "$PORT")"
    say "stopped"
    ;;
status)
    if [[ $PORT_GIVEN -eq 1 ]]; then
        status_one "$PORT"
        exit $?
    fi
    shopt -s nullglob
    files=("$RUN_DIR"/smollm2-*.pid)
    shopt -u nullglob
    if [[ ${#files[@]} -eq 0 ]]; then
        say "no server started by this script (no PID file in $RUN_DIR)"
        exit 3
    fi
    rc=3
    for f in "${files[@]}"; do
        p="${f##*/smollm2-}"
        p="${p%.pid}"
        if status_one "$p"; then rc=0; fi
    done
    exit $rc
    ;;
*)
    die "unknown command '$CMD': start, stop or status (see --help)"
    ;;
esac
