# check_argv NET: fails (returns 1) if the command line of any process on this machine holds a
# secret of the network at NET, listing each such process; on success prints one line saying how
# many it read. Argv is readable by every local user (/proc/PID/cmdline), a process's environment
# by its owner only, so secrets must travel in files or the environment (issue #37).
#
# The secrets: each password under NET/secrets/ (secret_of, fabric-network/lib/common.sh) and
# the value of each variable of NET/chaincode.env named like a password, secret, token or API
# key (as render_node redacts them). Every process on the machine is read, not only the
# network's: a secret on any command line is out. The network's own (its pid files' processes,
# their descendants, and any naming NET) are counted, and the check refuses to pass with none
# of them running or no secret to look for: it would have checked nothing.
#
# The secrets never leave this shell: matched with bash's own [[ ]], never passed to a command
# as an argument, and shown by their file's name only. Short-lived processes (fabric-ca-client)
# are gone before any look at /proc: tests/live/argv-test.sh records theirs.
#
# argv_secrets_in NET < LINES: the same match on lines "LABEL<TAB>COMMAND LINE" read from stdin
# (argv-test.sh feeds it the fake Fabric CA binaries' records); prints each line holding a
# secret, the secret replaced by <secret NAME>, and returns 1 if there is one.

# ARGV_SECRETS (value -> name) of network $1; fails if there is none.
argv_load_secrets() {
  local net=$1 f name value secret_name='PASSWORD|SECRET|TOKEN|APIKEY|API_KEY'
  unset ARGV_SECRETS; declare -gA ARGV_SECRETS=()
  for f in "$net"/secrets/*; do
    [ -f "$f" ] || continue
    value=$(<"$f")
    [ -z "$value" ] || ARGV_SECRETS[$value]=secrets/${f##*/}
  done
  if [ -f "$net/chaincode.env" ]; then
    while IFS= read -r value; do
      name=${value%%=*}; value=${value#*=}
      # (Shorter values would match by chance; a real token is longer.)
      [[ $name =~ $secret_name && ${#value} -ge 8 ]] || continue
      ARGV_SECRETS[$value]=chaincode.env:$name
    done <"$net/chaincode.env"
  fi
  [ "${#ARGV_SECRETS[@]}" -gt 0 ] ||
    { echo "check_argv: no secret under $net/secrets/ to look for: is $net the state folder of a network that is up?"; return 1; }
}

# Line $1 with every secret replaced by its name, in ARGV_SHOWN; returns 1 if it held none.
argv_mask() {
  local s held=1
  ARGV_SHOWN=$1
  for s in "${!ARGV_SECRETS[@]}"; do
    if [[ $ARGV_SHOWN == *"$s"* ]]; then ARGV_SHOWN=${ARGV_SHOWN//"$s"/<secret ${ARGV_SECRETS[$s]}>}; held=0; fi
  done
  return "$held"
}

argv_secrets_in() {
  local label line found=0
  argv_load_secrets "$1" || return 1
  while IFS=$'\t' read -r label line; do
    if argv_mask "$line"; then echo "$label: ${ARGV_SHOWN:0:400}"; found=1; fi
  done
  return "$found"
}

check_argv() {
  local net=${1:?usage: check_argv NETWORK_DIR}
  local IFS=' ' d pid f stat fields changed found=0 procs=0 ours=0
  local -a args
  local -A ppid=() cmd=() of_net=()
  argv_load_secrets "$net" || return 1
  # Every process's parent and command line (each read once: a process may exit meanwhile).
  for d in /proc/[0-9]*; do
    pid=${d#/proc/}
    mapfile -d '' -t args 2>/dev/null <"$d/cmdline" || continue
    [ "${#args[@]}" -gt 0 ] || continue # a kernel thread, or gone
    IFS= read -r stat 2>/dev/null <"$d/stat" || continue
    read -r -a fields <<<"${stat##*) }" # after the name, which may hold spaces: state, ppid, ...
    ppid[$pid]=${fields[1]}; cmd[$pid]="${args[*]}"
  done
  # The network's: its pid files' processes (by node), their descendants, those naming its folder.
  for f in "$net"/pids/*.pid; do
    [ -f "$f" ] || continue
    pid=$(<"$f")
    [[ $pid =~ ^[0-9]+$ ]] && [ -n "${cmd[$pid]:-}" ] || continue # a node that stopped
    f=${f##*/}; of_net[$pid]=${f%.pid}
  done
  changed=1
  while [ "$changed" = 1 ]; do
    changed=0
    for pid in "${!ppid[@]}"; do
      [ -z "${of_net[$pid]:-}" ] && [ -n "${of_net[${ppid[$pid]}]:-}" ] || continue
      of_net[$pid]="under ${of_net[${ppid[$pid]}]#under }"; changed=1
    done
  done
  for pid in "${!cmd[@]}"; do
    [ -n "${of_net[$pid]:-}" ] || [[ ${cmd[$pid]} != *"$net"* ]] || of_net[$pid]="naming $net"
  done
  for pid in "${!cmd[@]}"; do
    procs=$((procs + 1))
    [ -z "${of_net[$pid]:-}" ] || ours=$((ours + 1))
    argv_mask "${cmd[$pid]}" || continue
    echo "pid $pid (${of_net[$pid]:-not of the network}): ${ARGV_SHOWN:0:400}"
    found=1
  done
  [ "$found" = 0 ] || return 1
  [ "$ours" -gt 0 ] ||
    { echo "check_argv: no process of the network at $net runs (no live pid in $net/pids/*.pid, none naming it): check while the network is up"; return 1; }
  echo "the command lines of $procs processes ($ours of the network) hold none of its ${#ARGV_SECRETS[@]} secrets"
}

# check_logs NET: fails if any log of the network at NET ($NET/logs) holds one of its secrets,
# listing each such line (the secret shown by its file's name); on success one line.
check_logs() {
  local net=${1:?usage: check_logs NETWORK_DIR} f lines=0 found
  argv_load_secrets "$net" || return 1
  for f in "$net"/logs/*.log; do lines=$((lines + $(wc -l <"$f"))); done
  found=$(for f in "$net"/logs/*.log; do sed "s|^|${f##*/}\t|" "$f"; done | argv_secrets_in "$net") || {
    echo "$found"; return 1; }
  echo "the $lines lines of $(find "$net/logs" -name '*.log' | wc -l) logs hold none of its ${#ARGV_SECRETS[@]} secrets"
}
