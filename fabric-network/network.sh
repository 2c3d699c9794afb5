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
#   network.sh leader                                  the orderer leading consensus now, and
#                                                      its host ("NODE HOST"; nothing mid-election)
#   network.sh deploy                                  (re)deploy changed chaincode servers
#                                                      ($SKILLCHAIN_CHAINCODE_DIR: servers built elsewhere)
#   network.sh org add|remove fleet2 [--signers ORG,...]
#                                                      a second robot vendor (Fleet2MSP) joins the
#                                                      running channel: its own CA, peer and
#                                                      identities, its MSP definition handed over
#                                                      in exchange/fleet2/, a config update signed
#                                                      by a MAJORITY of the channel's admins, the
#                                                      chaincodes committed again with it in their
#                                                      endorsement policy (docs/deploy.md); remove
#                                                      undoes it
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
  phase "chaincodes (ccaas, endorsement $(endorsement_policy))"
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
  local dir; dir=$(mktemp -d)
  config_fetch fleet "$dir"
  echo "channel $CHANNEL: height $(channel_height fleet) blocks; application orgs: $(application_orgs "$dir" | tr '\n' ' ')"
  rm -rf "$dir"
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
  phase "chaincodes (ccaas, endorsement $(endorsement_policy))"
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
  case "$org" in fleet|users|oracle) ;; fleet2) org_joined fleet2 || fail "enroll: fleet2 has not joined (network.sh org add fleet2)" ;; *) fail "enroll: org '$org' has no client identities: fleet, users, oracle or fleet2" ;; esac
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

# An org joining the running channel, or leaving it: `org add|remove ORG [--signers ORG,...]`.
# ORG is one whose nodes topology.conf marks when=joined (fleet2). --signers: whose admins sign the
# config update (default: as many of the channel's application orgs as its Admins policy,
# MAJORITY, requires; the tests give too few to see the orderer refuse it).
cmd_org() {
  local usage="usage: network.sh org add|remove ORG [--signers ORG,ORG...]"
  local action=${1:-} org=${2:-} signers="" n joinable=""
  case "$action" in add|remove) ;; *) fail "$usage" ;; esac
  shift 2 || fail "$usage"
  while [ $# -gt 0 ]; do
    case "$1" in
      --signers) [ $# -gt 1 ] || fail "--signers needs orgs, e.g. fleet,users"; signers=${2//,/ }; shift ;;
      *) fail "org: unknown option '$1' ($usage)" ;;
    esac
    shift
  done
  for n in "${NODES[@]}"; do [ "${WHEN[$n]:-}" = joined ] && joinable+=" ${NODE_ORG[$n]}"; done
  [[ " $joinable " == *" $org "* ]] || fail "org $action: '$org' has no when=joined nodes in $TOPOLOGY (orgs that may join: ${joinable# })"
  for n in $signers; do
    [ -n "${MSP_OF[$n]:-}" ] && [ "$n" != orderer ] && [ "$n" != "$org" ] || fail "--signers: '$n' is not an application org of the channel"
  done
  require_binaries
  running_pid "$(gateway_peer_of fleet)" >/dev/null || fail "the network is not up (network.sh up)"
  ! on_hosts || fail "org $action: not on hosts yet (the network runs with --hosts; use one on loopback)"
  "org_$action" "$org" "$signers"
}

# The signer orgs of a change of the Application group whose config is in DIR: $2 if given,
# else the first MAJORITY of the channel's application orgs (those this script holds admins of).
config_signers() {
  local dir=$1 given=$2 msp org have=() need
  [ -z "$given" ] || { echo "$given"; return; }
  for msp in $(application_orgs "$dir"); do
    for org in "${!MSP_OF[@]}"; do [ "${MSP_OF[$org]}" = "$msp" ] && have+=("$org"); done
  done
  need=$(( $(application_orgs "$dir" | wc -l) / 2 + 1 ))
  echo "${have[@]:0:$need}"
}

# Org $1 joins: its own step (its CA, keys and identities in its own folder; what it hands to the
# channel's admins written to the exchange folder), then the channel's admins' config update, its
# peer joined, the chaincodes approved by it and committed again with a policy that includes it.
org_add() {
  local org=$1 signers=$2 msp=${MSP_OF[$1]} ex=$NET/exchange/$1 dir p
  ! org_joined "$org" || fail "org add: $org has joined already (network.sh org remove $org first)"
  dir=$NET/config-updates/add-$org
  trap 'echo "network.sh: org add '"$org"' failed before the channel changed; removing what it made of '"$org"'" >&2; org_forget '"$org"' >&2' EXIT
  mkdir -p "$NET/orgs"; : >"$NET/orgs/$org"
  phase "$org's own step: its CA, peer and identities in $(org_dir "$org"); what it hands over in $ex"
  org_crypto "$org"
  write_org_definition "$org" "$ex"
  make_private
  config_fetch fleet "$dir"
  signers=$(config_signers "$dir" "$signers")
  phase "the channel's admins: $msp into the Application group, signed by the admins of $(msp_list $signers)"
  jq --arg msp "$msp" --slurpfile org "$ex/$msp.json" '.channel_group.groups.Application.groups[$msp] = $org[0]' \
    "$dir/config.json" >"$dir/modified.json"
  # shellcheck disable=SC2086  # one org a word
  config_update "$dir" $signers
  trap 'echo "network.sh: org add '"$org"' failed after '"$msp"' joined the channel; network.sh org remove '"$org"' or down" >&2' EXIT
  phase "$org's peer joins from block 0, fetched from the orderer by $org's admin"
  for p in $(nodes_of peer); do
    [ "${NODE_ORG[$p]}" = "$org" ] || continue
    write_launcher "$p"
    start_node "$p" "${HOST[$p]}:${PORT[$p]}"
    fetch_genesis "$org" "${STATE[$p]}/$CHANNEL-0.block"
    join_peer "$p" "${STATE[$p]}/$CHANNEL-0.block"
    wait_caught_up "$p"
  done
  phase "chaincodes: $org installs and approves; definitions committed again (endorsement $(endorsement_policy))"
  write_chaincode_clients
  deploy_chaincodes
  make_private
  wait_for_discovery $(nodes_of chaincode)
  trap - EXIT
  phase "org add: $msp is on channel $CHANNEL ($(nodes_of peer | tr '\n' ' ')); its identities: $(org_dir "$org")/users"
}

# Org $1 leaves: the config update removing it from the Application group, the chaincode
# definitions committed again with the policy without it, its nodes stopped and its state removed.
org_remove() {
  local org=$1 signers=$2 msp=${MSP_OF[$1]} dir
  org_joined "$org" || fail "org remove: $org has not joined (network.sh org add $org)"
  dir=$NET/config-updates/remove-$org
  config_fetch fleet "$dir"
  signers=$(config_signers "$dir" "$signers")
  phase "the channel's admins: $msp out of the Application group, signed by the admins of $(msp_list $signers)"
  jq --arg msp "$msp" 'del(.channel_group.groups.Application.groups[$msp])' "$dir/config.json" >"$dir/modified.json"
  # shellcheck disable=SC2086
  config_update "$dir" $signers
  org_forget "$org"
  phase "chaincodes: definitions committed again (endorsement $(endorsement_policy))"
  write_chaincode_clients
  deploy_chaincodes
  wait_for_discovery $(nodes_of chaincode)
  phase "org remove: $msp left channel $CHANNEL; its nodes stopped, its state removed"
}

# Waits until peer $1, joined from block 0, has the blocks the fleet's peer has: until it has
# the config block that made its org a member, it refuses its own org's proposals.
wait_caught_up() {
  local p=$1 org=${NODE_ORG[$1]} want have i
  want=$(channel_height fleet)
  for i in $(seq 1 120); do
    have=$(channel_height "$org")
    [ -n "$have" ] && [ "$have" -ge "$want" ] && return 0
    sleep 0.5
  done
  node_failed "$p" "has ${have:-no} blocks of $CHANNEL after 60 s, not the $want of $(gateway_peer_of fleet)"
}

# The height of the channel on org $1's peer, or nothing (a peer that has not caught up refuses
# its own org's admin).
channel_height() {
  { as_admin "$1" "$FABRIC_BIN/peer" channel getinfo -c "$CHANNEL" 2>/dev/null || true; } | sed -n 's/.*"height":\([0-9]*\).*/\1/p'
}

msp_list() { local o; for o in "$@"; do printf '%s ' "${MSP_OF[$o]}"; done | sed 's/ $//'; }

# Block 0 of the channel, as org $1's admin fetches it from the orderer once its org is a
# member (the orderer may take a moment to apply the config update).
fetch_genesis() {
  local org=$1 out=$2 i
  for i in $(seq 1 20); do
    # shellcheck disable=SC2016
    as_admin "$org" sh -c '"$0" channel fetch 0 "$1" -c "$2" $SKILLCHAIN_ORDERER_ARGS' \
      "$FABRIC_BIN/peer" "$out" "$CHANNEL" >>"$(log_file "$org-fetch")" 2>&1 && return 0
    sleep 0.5
  done
  tail -n 5 "$(log_file "$org-fetch")" >&2
  fail "${MSP_OF[$org]}'s admin could not fetch block 0 of $CHANNEL (log: $(log_file "$org-fetch"))"
}

# What org $1 hands to the channel's admins, as consortium admins would mail it (no key): its MSP
# folder (CA and TLS CA certificates, NodeOUs), its admin's certificate, and its definition for
# the Application group with its anchor peer (configtxgen -printOrg).
write_org_definition() {
  local org=$1 ex=$2 msp=${MSP_OF[$1]}
  mkdir -p "$ex"
  cp -r "$(org_dir "$org")/msp" "$ex/msp"
  cp "$(user_dir "$org" admin)/msp/signcerts/cert.pem" "$ex/admin-cert.pem"
  { echo "Organizations:"; org_block "$org"; } | sed "s#MSPDir: .*#MSPDir: $ex/msp#" >"$ex/configtx.yaml"
  "$FABRIC_BIN/configtxgen" -configPath "$ex" -printOrg "$msp" >"$ex/$msp.json" 2>>"$(log_file configtxgen)" ||
    { tail -n 5 "$(log_file configtxgen)" >&2; fail "configtxgen could not print $msp's definition (log: $(log_file configtxgen))"; }
}

# Stops org $1's nodes (by pid) and removes its state: its folder, its nodes', its secrets, what it
# handed over, its mark as joined.
org_forget() {
  local org=$1 n
  for n in $(nodes_of peer | tac) $(nodes_of ca); do
    [ "${NODE_ORG[$n]}" = "$org" ] || continue
    stop_node "$n"
    rm -rf "${STATE[$n]}"
    rm -f "$NET/secrets/$n".*
  done
  rm -rf "$(org_dir "$org")" "$NET/exchange/$org" "$NET/secrets/$org".*
  rm -f "$NET/orgs/$org"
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
  leader) consensus_leader ;;
  deploy) cmd_deploy ;;
  enroll) shift; cmd_enroll "$@" ;;
  logs) shift; cmd_logs "$@" ;;
  start) shift; cmd_start "$@" ;;
  stop) shift; cmd_stop "$@" ;;
  render) shift; cmd_render "$@" ;;
  exec) shift; cmd_exec "$@" ;;
  link) shift; cmd_link "$@" ;;
  org) shift; cmd_org "$@" ;;
  *) sed -n '2,/^# The Rust programs/{/^# The Rust/!p}' "$0" | sed 's/^# \{0,1\}//'; [ -z "${1:-}" ] || exit 2 ;;
esac
