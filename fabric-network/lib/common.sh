# Shared by network.sh and env.sh: where things are, the topology, and the processes network.sh
# starts (each tracked by a pid file and stopped by that pid, never by name).

shopt -s inherit_errexit 2>/dev/null || true
FN_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
REPO_DIR=$(cd "$FN_DIR/.." && pwd)
FABRIC_VERSION=3.1.5
FABRIC_HOME=${SKILLCHAIN_FABRIC_HOME:-$HOME/.cache/skillchain/fabric-$FABRIC_VERSION}
FABRIC_BIN=$FABRIC_HOME/bin
# The network's state (crypto, ledgers, logs, pid files): inside the clone's ignored out/ folder
# unless told otherwise.
NET=${SKILLCHAIN_NETWORK_DIR:-$REPO_DIR/out/network}
TOPOLOGY=${SKILLCHAIN_TOPOLOGY:-$FN_DIR/topology.conf}
CHANNEL=skillchain
CARGO_PROFILE=${SKILLCHAIN_CARGO_PROFILE:-release}
# Node logs: Fabric's format without terminal colours; per-call gRPC and gossip lines only when
# something goes wrong.
NODE_LOGGING_FORMAT='%{time:2006-01-02 15:04:05.000 MST} [%{module}] %{shortfunc} -> %{level:.4s} %{message}'
NODE_LOGGING_SPEC='info:grpc,comm.grpc.server,gossip=warning'

# fleet2, a second robot vendor, is not in the genesis block: `network.sh org add fleet2` joins
# it to the running channel (its nodes are topology.conf's when=joined lines).
declare -A MSP_OF=([orderer]=OrdererMSP [fleet]=FleetMSP [users]=UsersMSP [oracle]=OracleMSP [fleet2]=Fleet2MSP)
# The robot vendors: on the contracts' roster (planner GetRoster) as vendors, whose admins
# register robots and whose robots do steps. Which orgs are members at all is the ledger's.
VENDOR_ORGS=" fleet fleet2 "
declare -A KIND NODE_ORG HOST PORT OPS CC ADMIN WHEN STATE NET_HOST
NODES=()
# The orgs of the channel's genesis block, each bootstrapped by `network.sh org init ORG`.
# shellcheck disable=SC2034  # read by network.sh and lib/
FOUNDERS=(orderer fleet users oracle)

# The build's own umask: network.sh's 077 is for the network's state, not for target/.
cargo_build() { (cd "$REPO_DIR" && umask 022 && cargo build --profile "$CARGO_PROFILE" --locked "$@"); }
# Every Rust program a network runs (chaincode servers, the CLI, the oracle daemon, the robot
# DApp), always built as one set: cargo unifies features per build, so building another set of
# packages would compile the crates they share once more. The demo, the test command and up all
# build through here.
build_programs() {
  cargo_build "$@" -p skillchain-chaincode -p skillchain-cli -p skillchain-oracle -p skillchain-robot-dapp --bins
}
cargo_bin() {
  local dir=$CARGO_PROFILE
  [ "$dir" = dev ] && dir=debug
  echo "${CARGO_TARGET_DIR:-$REPO_DIR/target}/$dir/$1"
}

fail() { printf 'network.sh: %s\n' "$*" >&2; exit 1; }

load_topology() {
  [ -f "$TOPOLOGY" ] || fail "no topology file at $TOPOLOGY"
  local kind name org host port more kv n=0
  while read -r kind name org host port more; do
    n=$((n + 1))
    case "$kind" in ''|\#*) continue ;; esac
    case "$kind" in ca|orderer|peer|chaincode) ;; *) fail "$TOPOLOGY line $n: unknown node kind '$kind' (ca, orderer, peer, chaincode)" ;; esac
    [[ "$port" =~ ^[0-9]+$ ]] || fail "$TOPOLOGY line $n: node $name has port '$port', not a number"
    [ "$org" = - ] || [ -n "${MSP_OF[$org]:-}" ] || fail "$TOPOLOGY line $n: node $name names org '$org' (${!MSP_OF[*]})"
    [ "$kind" != chaincode ] || [[ "$name" =~ ^[a-z0-9]+\.$org$ ]] ||
      fail "$TOPOLOGY line $n: chaincode server '$name' of org '$org': name it CHAINCODE.$org (e.g. planner.$org), each org runs its own"
    NODES+=("$name"); KIND[$name]=$kind; NODE_ORG[$name]=$org; HOST[$name]=$host; PORT[$name]=$port
    STATE[$name]=$NET/nodes/$name
    for kv in $more; do
      case "$kv" in
        ops=*) OPS[$name]=${kv#ops=} ;;
        cc=*) CC[$name]=${kv#cc=} ;;
        admin=*) ADMIN[$name]=${kv#admin=} ;;
        when=*) WHEN[$name]=${kv#when=} ;;
        state=*) STATE[$name]=${kv#state=} ;;
        host=*) NET_HOST[$name]=${kv#host=} ;;
        *) fail "$TOPOLOGY line $n: unknown setting '$kv' of node $name" ;;
      esac
    done
  done < "$TOPOLOGY"
  if on_hosts; then use_host_names; fi
}

# Whether this network runs on hosts (`up --hosts`, lib/hosts.sh): its hosts file says so.
on_hosts() { [ -f "$NET/hosts" ]; }

# On hosts every node's address is its host's name (on loopback: the topology's address).
use_host_names() {
  local n
  for n in "${NODES[@]}"; do
    [ -n "${NET_HOST[$n]:-}" ] || fail "$TOPOLOGY: node $n names no host (host=NAME), which up --hosts needs"
    HOST[$n]=${NET_HOST[$n]}
  done
}

# The consensus the network was brought up with: raft (default) or bft.
consensus() { cat "$NET/consensus" 2>/dev/null || echo raft; }

# Whether org $1 joined the running channel (`network.sh org add`): from the start of its own
# step, so that down stops its nodes whatever step failed.
org_joined() { [ -e "$NET/orgs/$1" ]; }

# How many orderers the network runs: the topology's first N (up --orderers N); by default four
# under SmartBFT (3f+1 for f = 1), one under Raft.
orderer_count() {
  cat "$NET/orderers" 2>/dev/null || if [ "$(consensus)" = bft ]; then echo 4; else echo 1; fi
}

# Refuses an ordering service of $1 orderers under consensus $2 that cannot be: more than the
# topology has, or a SmartBFT one that outlives no faulty orderer.
check_orderers() {
  local n=$1 mode=$2 have=0 o
  for o in "${NODES[@]}"; do [ "${KIND[$o]}" != orderer ] || have=$((have + 1)); done
  [[ "$n" =~ ^[1-9][0-9]?$ ]] && [ "$n" -le "$have" ] || fail "--orderers '$n': 1 to $have (the orderers of $TOPOLOGY)"
  [ "$mode" != bft ] || [ "$n" -ge 4 ] || fail "--orderers $n: SmartBFT needs 3f+1 orderers, at least 4 (f = 1)"
}

# Nodes of a kind that this network runs (the first orderer_count orderers, nodes marked
# when=joined only once their org joined).
nodes_of() {
  local want=$1 n orderers=0 limit
  limit=$(orderer_count)
  for n in "${NODES[@]}"; do
    [ "${KIND[$n]}" = "$want" ] || continue
    [ "${WHEN[$n]:-}" = joined ] && ! org_joined "${NODE_ORG[$n]}" && continue
    if [ "$want" = orderer ]; then
      orderers=$((orderers + 1))
      [ "$orderers" -le "$limit" ] || continue
    fi
    echo "$n"
  done
}

# Every node this network runs, and each listener of node $1 as host:port.
all_nodes() { nodes_of ca; nodes_of orderer; nodes_of peer; nodes_of chaincode; }

# The nodes of kind $1 that org $2 runs.
org_nodes_of() {
  local n
  for n in $(nodes_of "$1"); do [ "${NODE_ORG[$n]}" != "$2" ] || echo "$n"; done
}

# A chaincode server's node is CHAINCODE.ORG (topology.conf): the chaincode it serves.
chaincode_of() { echo "${1%%.*}"; }
# The chaincodes of the topology, once each, in its order.
# shellcheck disable=SC2046
chaincodes() { local n; for n in $(nodes_of chaincode); do chaincode_of "$n"; done | awk '!seen[$0]++'; }
# The servers of chaincode $1 this network runs: one per peer org (fleet2's once it joined).
servers_of() { local n; for n in $(nodes_of chaincode); do [ "$(chaincode_of "$n")" != "$1" ] || echo "$n"; done; }

# The orgs that run peers: each joins them to the channel, installs the chaincode packages and
# approves the definitions.
peer_orgs() { local p; for p in $(nodes_of peer); do echo "${NODE_ORG[$p]}"; done | awk '!seen[$0]++'; }

# The orgs whose nodes topology.conf marks when=joined (fleet2), once each.
joinable_orgs() {
  local n
  for n in "${NODES[@]}"; do [ "${WHEN[$n]:-}" != joined ] || echo "${NODE_ORG[$n]}"; done | awk '!seen[$0]++'
}

# The machines' nodes: what this network runs, and the nodes of orgs that may join it and have
# not yet (their machines exist before they join: on hosts, their namespaces and links).
machine_nodes() {
  local n
  all_nodes
  for n in "${NODES[@]}"; do
    [ "${WHEN[$n]:-}" = joined ] && ! org_joined "${NODE_ORG[$n]}" && echo "$n"
  done
  return 0
}

# The machine node $1 runs on, by name (host=; a topology without it: its address), and the
# nodes this network runs on machine $1.
node_host() { echo "${NET_HOST[$1]:-${HOST[$1]}}"; }
nodes_on() {
  local n
  for n in $(all_nodes); do [ "$(node_host "$n")" != "$1" ] || echo "$n"; done
}
# The machines of nodes $@, in their order, once each.
hosts_of() {
  local n
  for n in "$@"; do node_host "$n"; done | awk '!seen[$0]++'
}

# The listener that tells node $1 has started: an orderer's admin port (it serves no channel
# before osnadmin joins it to one), every other node's own port.
node_listen() {
  if [ "${KIND[$1]}" = orderer ]; then echo "${HOST[$1]}:${ADMIN[$1]}"; else echo "${HOST[$1]}:${PORT[$1]}"; fi
}

node_ports() {
  local n=$1
  echo "${HOST[$n]}:${PORT[$n]}"
  [ -n "${OPS[$n]:-}" ] && echo "${HOST[$n]}:${OPS[$n]}"
  [ -n "${ADMIN[$n]:-}" ] && echo "${HOST[$n]}:${ADMIN[$n]}"
  [ -n "${CC[$n]:-}" ] && echo "${HOST[$n]}:${CC[$n]}"
  return 0
}

# The peer an org's clients talk to: its own first peer, else (the oracle org runs none) the
# first peer of the topology.
gateway_peer_of() {
  local org=$1 p first=
  for p in $(nodes_of peer); do
    [ -n "$first" ] || first=$p
    [ "${NODE_ORG[$p]}" = "$org" ] && { echo "$p"; return; }
  done
  echo "$first"
}

org_dir() { echo "$NET/crypto/$1"; }
# What org $1 hands to the others (no key), as consortium admins would mail it.
exchange_dir() { echo "$NET/exchange/$1"; }
node_dir() { echo "$(org_dir "${NODE_ORG[$1]}")/nodes/$1"; }
user_dir() { echo "$(org_dir "$1")/users/$2"; }
org_ca_cert() { echo "$(org_dir "$1")/ca.pem"; }
# Org $2's CA certificate (the root of its TLS certificates) as org $1 has it: its own, or the
# copy org $2 handed over in its exchange folder (an org reads nothing of another's crypto/).
ca_cert_seen_by() {
  if [ "$1" = "$2" ]; then org_ca_cert "$2"; else echo "$(exchange_dir "$2")/msp/tlscacerts/ca.pem"; fi
}
first_orderer() { nodes_of orderer | head -n 1; }
orderer_endpoint() { local o; o=$(first_orderer); echo "${HOST[$o]}:${PORT[$o]}"; }

pid_file() { echo "$NET/pids/$1.pid"; }
log_file() { echo "$NET/logs/$1.log"; }

# A process that has exited but not been reaped yet (its parent, network.sh, is gone) is a
# zombie: it counts as stopped. One look (ps fails for no such process): a zombie reaped between
# two looks would pass for running.
alive() { local stat; stat=$(ps -o stat= -p "$1" 2>/dev/null) && [ "${stat:0:1}" != Z ]; }

running_pid() {
  local f pid
  f=$(pid_file "$1")
  [ -f "$f" ] || return 1
  pid=$(cat "$f")
  alive "$pid" && echo "$pid"
}

port_taken() { (exec 3<>"/dev/tcp/$1/$2") 2>/dev/null; }

# Starts node $1 from its launch script (nodes/<name>/run.sh, which execs the binary, so the pid
# recorded is the node's own) and waits until it listens on $2 (host:port).
start_node() {
  local name=$1 listen=$2 host port log i
  host=${listen%:*}; port=${listen##*:}
  # On hosts the name may lead to a Toxiproxy listener: the node itself listens at its host's.
  if on_hosts; then host=$(host_address "$host"); fi
  if running_pid "$name" >/dev/null; then return 0; fi
  port_taken "$host" "$port" && fail "cannot start $name: $listen is already taken by another process (change its port in $TOPOLOGY)"
  log=$(log_file "$name")
  mkdir -p "$NET/pids" "$NET/logs"
  nohup bash "${STATE[$name]}/run.sh" >>"$log" 2>&1 </dev/null &
  echo $! >"$(pid_file "$name")"
  for i in $(seq 1 300); do
    port_taken "$host" "$port" && return 0
    if ! running_pid "$name" >/dev/null; then
      node_failed "$name" "exited before listening on $listen"
    fi
    sleep 0.1
  done
  node_failed "$name" "did not listen on $listen within 30 s"
}

node_failed() {
  local name=$1 why=$2
  echo "network.sh: $name $why; last lines of $(log_file "$name"):" >&2
  tail -n 15 "$(log_file "$name")" | sed 's/^/    /' >&2
  exit 1
}

# SIGTERM, then SIGKILL after a grace period: fabric-shim 0.1.1 servers used to ignore SIGTERM,
# and a node that hangs must not keep `down` from finishing.
stop_node() {
  local name=$1 grace=${2:-10} pid i
  pid=$(running_pid "$name") || { rm -f "$(pid_file "$name")"; return 0; }
  kill -TERM "$pid" 2>/dev/null || true
  for i in $(seq 1 $((grace * 10))); do
    alive "$pid" || break
    sleep 0.1
  done
  if alive "$pid"; then
    echo "  $name (pid $pid) still running after ${grace} s: SIGKILL" >&2
    kill -KILL "$pid" 2>/dev/null || true
  fi
  rm -f "$(pid_file "$name")"
}

# A secret for a CA identity, made once per network and kept in its state folder only.
secret_of() {
  local f="$NET/secrets/$1"
  if [ ! -f "$f" ]; then
    mkdir -p "$NET/secrets" && chmod 700 "$NET/secrets"
    (umask 077; head -c 18 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$f")
  fi
  cat "$f"
}
