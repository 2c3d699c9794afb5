#!/usr/bin/env bash
# The SkillChain Fabric network as native processes (no Docker): Fabric CA per org, Raft (or
# SmartBFT) orderers, one peer per org, channel `skillchain`, the oracle and planner chaincodes
# as services, the paper's fleet registered. Addresses come from topology.conf, identities from
# identities.conf; state (crypto, ledgers, logs, pid files) goes to $SKILLCHAIN_NETWORK_DIR
# (default out/network in the clone). Binaries: fabric-network/install.sh.
#
#   network.sh up [--bft] [--hosts [--links toxiproxy]] [--oracle-mode committee|report]
#                 [--batch-timeout DURATION] [--request-timeout SECONDS]
#                                                      from nothing to a deployed channel
#                                                      (--oracle-mode: committee, the default, has
#                                                      no trusted aggregator: one oracle node per
#                                                      provider; report is the paper's, one node
#                                                      trusted to relay every answer)
#                                                      (--hosts: each host of topology.conf a
#                                                      network namespace, lib/hosts.sh; root;
#                                                      --links toxiproxy: every link into a host
#                                                      through Toxiproxy, lib/links.sh)
#   network.sh link HOST|all latency MS [JITTER] | bandwidth KB/S | cut | heal | clear | show
#                                                      the links into a host (--links toxiproxy)
#   network.sh down                                    stop what up started, remove its state
#   network.sh status                                  what runs, what is committed
#   network.sh deploy                                  (re)deploy changed chaincode servers
#                                                      ($SKILLCHAIN_CHAINCODE_DIR: servers built elsewhere)
#   network.sh enroll ORG NAME TYPE ATTRIBUTES         one more identity, as in identities.conf
#   network.sh logs NODE [-f]                          a node's log (NODE as in topology.conf)
#   network.sh stop NODE | start NODE                  one node, e.g. to test a failure
#   network.sh render NODE                             what NODE runs (command line, environment;
#                                                      secrets redacted), without starting it
#   network.sh exec [--host HOST] -- COMMAND...        COMMAND where the host names resolve (on
#                                                      hosts; in HOST's namespace with --host)
#
# The Rust programs (chaincode servers, the CLI that registers the fleet) are built with cargo's
# $SKILLCHAIN_CARGO_PROFILE (default release; the tests use dev, which they have built already).
#
# BatchTimeout (default 100ms): how long an orderer waits to fill a block. Fabric's sample value,
# 2s, adds up to 2 s to every transaction on a quiet network; 100ms keeps invoke-to-commit near
# 0.1 s. The trade: under sustained load below MaxMessageCount per 100 ms, more, smaller blocks
# (each signed, delivered and validated on its own), so peak throughput is a little lower.
set -euo pipefail
# The state folder is one user's: private keys, the Fabric CAs' configs (the registrar's
# password) and databases, the identities' passwords. Every file this script and the nodes it
# starts write is 0600 in 0700 folders (make_private fixes what a tool chmods itself);
# tests/live/network.sh checks that no secret is readable by anyone else.
umask 077
. "$(dirname "$0")/lib/common.sh"
. "$FN_DIR/lib/crypto.sh"
. "$FN_DIR/lib/channel.sh"
. "$FN_DIR/lib/deploy.sh"
. "$FN_DIR/lib/nodes.sh"
. "$FN_DIR/lib/hosts.sh"
. "$FN_DIR/lib/links.sh"
load_topology
# On hosts every command runs in a private mount namespace where $NET/hosts is /etc/hosts, so
# that it and every tool it runs (peer CLI, fabric-ca-client, curl) dial host names.
# (render and logs read files only.)
if on_hosts || { [ "${1:-}" = up ] && [[ " $* " == *" --hosts "* ]]; }; then
  case "${1:-}" in
    render|logs|up|'') ;;
    *)
      in_hosts_view bash "$0" "$@"
      # down removes $NET/hosts, which must not be mounted here then. (up makes its view itself.)
      case "$1" in down) leave_hosts_view ;; *) on_hosts && mount_hosts_view ;; esac ;;
  esac
fi

started=$SECONDS
phase() { printf '[network %4ds] %s\n' "$((SECONDS - started))" "$*"; }

require_binaries() {
  local b
  for b in peer orderer configtxgen osnadmin fabric-ca-server fabric-ca-client; do
    [ -x "$FABRIC_BIN/$b" ] || fail "missing $FABRIC_BIN/$b: run bash fabric-network/install.sh first"
  done
  [ -x "$FABRIC_HOME/builder/bin/detect" ] || fail "missing the ccaas builder in $FABRIC_HOME/builder: run bash fabric-network/install.sh first"
  command -v cargo >/dev/null || fail "cargo is needed to build the chaincode servers"
}

# The paper's fleet (plan/catalog/skillchain-rtd.json), registered by the fleet admin.
register_fleet() {
  local robot type
  cargo_build -p skillchain-cli --bin skillchain || fail "the skillchain CLI did not build"
  "$(cargo_bin skillchain)" robots register \
    --catalog "$REPO_DIR/plan/catalog/skillchain-rtd.json" \
    --connection "$(user_dir fleet admin)/connection.json" >>"$(log_file fleet-registration)" 2>&1 ||
    { tail -n 5 "$(log_file fleet-registration)" >&2; fail "the fleet could not be registered (log: $(log_file fleet-registration))"; }
  sed 's/^/  /' "$(log_file fleet-registration)"
}

# The oracle mode requests are submitted under (SetOracleMode, as the oracle org's admin). In
# committee mode the providers registered next (RegisterOracle) form each request's committee,
# one provider per oracle node.
set_oracle_mode() {
  "$(cargo_bin skillchain)" oracle mode "$1" \
    --connection "$(user_dir oracle admin)/connection.json" >>"$(log_file oracle-mode)" 2>&1 ||
    { tail -n 5 "$(log_file oracle-mode)" >&2; fail "the oracle mode could not be set (log: $(log_file oracle-mode))"; }
  sed 's/^/  /' "$(log_file oracle-mode)"
}

# Nothing of the state folder for anyone but its owner, whatever mode a tool gave a file.
make_private() { chmod -R go-rwx "$NET"; }

stop_all() {
  local n nodes
  nodes=$(all_nodes | tac)
  for n in $nodes; do
    if running_pid "$n" >/dev/null; then
      local t=$SECONDS
      stop_node "$n"
      echo "  stopped $n ($((SECONDS - t)) s)"
    fi
  done
}

cmd_up() {
  local batch_timeout=100ms mode=raft request_timeout=600 hosts=0 links=direct oracle_mode=committee args=("$@")
  while [ $# -gt 0 ]; do
    case "$1" in
      --bft) mode=bft ;;
      --hosts) hosts=1 ;;
      --links) [ "${2:-}" = toxiproxy ] || fail "--links takes toxiproxy (the default: hosts linked directly)"; links=$2; shift ;;
      --oracle-mode) case "${2:-}" in committee|report) oracle_mode=$2; shift ;; *) fail "--oracle-mode takes committee (the default) or report" ;; esac ;;
      --batch-timeout) [ $# -gt 1 ] || fail "--batch-timeout needs a duration (e.g. 100ms, 2s)"; batch_timeout=$2; shift ;;
      --request-timeout) [ $# -gt 1 ] || fail "--request-timeout needs whole seconds (e.g. 600)"; request_timeout=$2; shift ;;
      *) fail "up: unknown option '$1' (--bft, --hosts, --links toxiproxy, --oracle-mode committee|report, --batch-timeout DURATION, --request-timeout SECONDS)" ;;
    esac
    shift
  done
  [ "$links" = direct ] || [ "$hosts" = 1 ] || fail "--links toxiproxy routes the links between hosts: it needs --hosts"
  [[ "$batch_timeout" =~ ^[0-9]+(ms|s)$ ]] || fail "--batch-timeout '$batch_timeout': give milliseconds or seconds, e.g. 100ms or 2s"
  [[ "$request_timeout" =~ ^[1-9][0-9]{0,5}$ ]] || fail "--request-timeout '$request_timeout': give whole seconds, 1 to 604800"
  require_binaries
  local n
  # On hosts the namespaces are made here, in the machine's mount namespace (where `ip netns add`
  # must mount them for every later process to see), then this script goes on in its view.
  if [ "${SKILLCHAIN_HOSTS_PREPARED:-}" != "$NET" ]; then
    for n in $(all_nodes); do
      running_pid "$n" >/dev/null && fail "the network in $NET is already up ($n runs): network.sh down first"
    done
    ! on_hosts || fail "$NET holds a network on hosts: network.sh down first (it removes the namespaces too)"
    rm -rf "$NET"
    mkdir -p "$NET/logs" "$NET/pids"
    echo "$mode" >"$NET/consensus"
    # The chaincode servers' settings (every server of the channel must have the same).
    echo "SKILLCHAIN_REQUEST_TIMEOUT_SECONDS=$request_timeout" >"$NET/chaincode.env"
    if [ "$hosts" = 1 ]; then
      trap 'echo "network.sh: up --hosts failed; network.sh down removes what it made" >&2' EXIT
      phase "hosts: $(hosts_list | wc -l) network namespaces on bridge $HOSTS_BRIDGE ($HOSTS_SUBNET.0/24)"
      hosts_up
      export SKILLCHAIN_HOSTS_PREPARED=$NET
      in_hosts_view bash "$0" up "${args[@]}"
    fi
  fi
  if [ "$hosts" = 1 ]; then
    use_host_names
    if [ "$links" = toxiproxy ]; then
      phase "Toxiproxy: every link into a host through its listeners (API $TOXIPROXY_API)"
      links_up
    fi
    write_hosts_files
    write_org_hosts
    mount_hosts_view
    hosts_list | while read -r h; do echo "  $h $(host_address "$h")$(! links_proxied || echo ", reached at $(host_proxy_address "$h")")"; done
  fi
  local hp
  for n in $(all_nodes); do
    for hp in $(node_ports "$n"); do
      port_taken "$(real_address "${hp%:*}")" "${hp##*:}" && fail "port $hp of $n is already taken by another process: free it or change $n in $TOPOLOGY"
    done
  done
  trap 'echo "network.sh: up failed; stopping what it started (state kept in $NET for inspection; network.sh down removes it)" >&2; stop_all >&2' EXIT
  phase "Fabric CAs and identities (TLS on; attributes from identities.conf)"
  make_crypto
  make_private
  phase "orderers ($mode, BatchTimeout $batch_timeout), peers, channel $CHANNEL"
  make_channel "$batch_timeout"
  phase "chaincodes (ccaas, endorsement $ENDORSEMENT_POLICY)"
  deploy_chaincodes
  wait_for_discovery $(nodes_of chaincode)
  phase "the paper's fleet"
  register_fleet
  phase "the oracle: $oracle_mode mode"
  set_oracle_mode "$oracle_mode"
  trap - EXIT
  phase "up: $(nodes_of orderer | wc -l) orderer(s) ($mode), $(nodes_of peer | tr '\n' ' ')on channel $CHANNEL; state in $NET"
  echo "  try: . fabric-network/env.sh users user1 && peer chaincode query -C $CHANNEL -n planner -c '{\"function\":\"GetCatalog\",\"Args\":[]}'"
}

cmd_down() {
  stop_all
  links_down
  local hosts=""
  if on_hosts || [ -n "$(hosts_left)" ]; then hosts_down; hosts=", its hosts' namespaces, veths, bridge and hosts files"; fi
  rm -rf "$NET"
  phase "down: nothing of the network runs; $NET removed$hosts"
}

cmd_status() {
  [ -d "$NET" ] || { echo "no network in $NET (network.sh up)"; return 0; }
  echo "network in $NET ($(consensus))"
  local n pid
  for n in $(all_nodes); do
    if pid=$(running_pid "$n"); then
      printf '  %-12s %-9s running  pid %-7s %s\n' "$n" "${KIND[$n]}" "$pid" "${HOST[$n]}:${PORT[$n]}"
    else
      printf '  %-12s %-9s stopped\n' "$n" "${KIND[$n]}"
    fi
  done
  running_pid "$(gateway_peer_of fleet)" >/dev/null || return 0
  echo "channel $CHANNEL: $(as_admin fleet "$FABRIC_BIN/peer" channel getinfo -c "$CHANNEL" 2>/dev/null | sed -n 's/.*"height":\([0-9]*\).*/height \1 blocks/p')"
  for n in $(nodes_of chaincode); do
    local def; def=$(committed_definition "$n")
    if [ -n "$def" ]; then
      echo "  chaincode $n: version ${def% *}, sequence ${def#* }"
    else
      echo "  chaincode $n: not committed"
    fi
  done
}

cmd_deploy() {
  require_binaries
  running_pid "$(gateway_peer_of fleet)" >/dev/null || fail "the network is not up (network.sh up)"
  phase "chaincodes (ccaas, endorsement $ENDORSEMENT_POLICY)"
  deploy_chaincodes
  make_private
  wait_for_discovery $(nodes_of chaincode)
}

# A new identity on the running network, as identities.conf describes one: registered and
# enrolled with its org's Fabric CA, with its connection file.
cmd_enroll() {
  local usage="usage: network.sh enroll ORG NAME TYPE ATTRIBUTES   e.g. enroll fleet atlas-3 client skillchain.role=robot,skillchain.robot=atlas-3 (ATTRIBUTES - for none)"
  [ $# -eq 4 ] || fail "$usage"
  local org=$1 name=$2 type=$3 attrs=$4
  case "$org" in fleet|users|oracle) ;; *) fail "enroll: org '$org' has no client identities: fleet, users or oracle" ;; esac
  [[ "$name" =~ ^[A-Za-z0-9][A-Za-z0-9._@-]{0,63}$ ]] || fail "enroll: name '$name': 1 to 64 letters, digits, '.', '_', '@' or '-'"
  case "$type" in client|admin) ;; *) fail "enroll: type '$type': client, or admin for an MSP admin" ;; esac
  [[ "$attrs" == - || "$attrs" =~ ^[A-Za-z0-9._-]+=[^,:]*(,[A-Za-z0-9._-]+=[^,:]*)*$ ]] ||
    fail "enroll: attributes '$attrs': name=value[,name=value...], or - for none"
  running_pid "$(ca_of "$org")" >/dev/null || fail "enroll: $(ca_of "$org") does not run (network.sh up first)"
  [ ! -e "$(user_dir "$org" "$name")" ] || fail "enroll: $name of $org exists already ($(user_dir "$org" "$name"))"
  enroll "$org" "$name" "$type" "$attrs" "$(user_dir "$org" "$name")" "$name"
  write_connection_file "$org" "$name"
  make_private
  echo "enrolled $name of ${MSP_OF[$org]} ($type, $attrs): $(user_dir "$org" "$name")/connection.json"
}

known_node() { { [ -n "${1:-}" ] && [ -n "${KIND[$1]:-}" ]; } || fail "unknown node '${1:-}': one of $(all_nodes | tr '\n' ' ')"; }

cmd_logs() {
  known_node "${1:-}"
  local log; log=$(log_file "$1")
  [ -f "$log" ] || fail "no log for $1 at $log"
  if [ "${2:-}" = -f ]; then tail -n 50 -F "$log"; else tail -n 50 "$log"; fi
}

cmd_start() {
  known_node "${1:-}"
  [ -f "${STATE[$1]}/run.sh" ] || fail "$1 was never set up here (network.sh up first)"
  local listen="${HOST[$1]}:${PORT[$1]}"
  [ "${KIND[$1]}" = orderer ] && listen="${HOST[$1]}:${ADMIN[$1]}"
  start_node "$1" "$listen"
  phase "started $1 (pid $(running_pid "$1"))"
}

cmd_render() {
  known_node "${1:-}"
  render_node "$1"
}

# COMMAND where the network's host names resolve (it runs in this script's private mount
# namespace, $NET/hosts over /etc/hosts), or with --host HOST inside that host's namespace.
cmd_exec() {
  local host=""
  if [ "${1:-}" = --host ]; then
    [ $# -gt 1 ] || fail "exec --host needs a host: one of $(hosts_list | tr '\n' ' ')"
    host=$2; shift 2
    hosts_list | grep -qx "$host" || fail "exec: no host '$host' in this network: $(hosts_list | tr '\n' ' ')"
  fi
  [ "${1:-}" = -- ] && shift
  [ $# -gt 0 ] || fail "usage: network.sh exec [--host HOST] -- COMMAND..."
  if [ -n "$host" ]; then exec ip netns exec "$host" "$@"; fi
  exec "$@"
}

cmd_stop() {
  known_node "${1:-}"
  stop_node "$1"
  phase "stopped $1"
}

case "${1:-}" in
  up) shift; cmd_up "$@" ;;
  down) cmd_down ;;
  status) cmd_status ;;
  deploy) cmd_deploy ;;
  enroll) shift; cmd_enroll "$@" ;;
  logs) shift; cmd_logs "$@" ;;
  start) shift; cmd_start "$@" ;;
  stop) shift; cmd_stop "$@" ;;
  render) shift; cmd_render "$@" ;;
  exec) shift; cmd_exec "$@" ;;
  link) shift; cmd_link "$@" ;;
  *) sed -n '2,29p' "$0" | sed 's/^# \{0,1\}//'; [ -z "${1:-}" ] || exit 2 ;;
esac
