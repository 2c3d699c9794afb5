#!/usr/bin/env bash
# The SkillChain Fabric network as native processes (no Docker): Fabric CA per org, Raft (or
# SmartBFT) orderers, one peer per org, channel `skillchain`, the oracle and planner chaincodes
# as services, the paper's fleet registered. Addresses come from topology.conf, identities from
# identities.conf; state (crypto, ledgers, logs, pid files) goes to $SKILLCHAIN_NETWORK_DIR
# (default out/network in the clone). Binaries: fabric-network/install.sh.
#
#   network.sh up [--bft] [--orderers N] [--hosts [--links toxiproxy]]
#                 [--oracle-mode committee|report] [--batch-timeout DURATION]
#                 [--request-timeout SECONDS] [--providers]
#                                                      from nothing to a deployed channel
#                                                      (--orderers N: the topology's first N
#                                                      orderers; default 1 under Raft, which 3
#                                                      make outlive one lost, and 4 under
#                                                      --bft, SmartBFT's least)
#                                                      (--oracle-mode: committee, the default, has
#                                                      no trusted aggregator: one oracle node per
#                                                      provider; report is the paper's, one node
#                                                      trusted to relay every answer)
#                                                      (--hosts: each host of topology.conf a
#                                                      network namespace, lib/hosts.sh; root;
#                                                      --links toxiproxy: every link into a host
#                                                      through Toxiproxy, lib/links.sh)
#                                                      = for each founding org `org init`, `host up`
#                                                      for each host, `channel create`, `channel join`
#                                                      for each peer org, then the chaincodes, the
#                                                      fleet and the oracle mode (--providers: and
#                                                      the paper's four providers, as `providers`)
# The same steps one at a time, each as the admin of one org on its own host would take it
# (docs/deploy.md; on one machine all share the state folder, and what travels between orgs is
# $SKILLCHAIN_NETWORK_DIR/exchange/<org>/):
#   network.sh org init ORG [--bft] [--orderers N]     ORG's own step (orderer, fleet, users, oracle):
#                                                      its CA started, its MSP, its nodes' and identities'
#                                                      material in crypto/ORG (keys stay there); its
#                                                      hand-over (MSP folder, admin certificate,
#                                                      definition with anchor peers; the orderer org's
#                                                      consenter certificates) in exchange/ORG
#                                                      (--bft, --orderers: the orderer org's
#                                                      consensus and orderers, as for up)
#   network.sh host up|down HOST                       start / stop (by pid) the nodes placed on HOST
#                                                      (topology.conf's host=; on loopback too)
#   network.sh channel create [--batch-timeout DURATION]
#                                                      the orderer org's admin: genesis block from the
#                                                      exchange folders, every orderer joined (osnadmin)
#   network.sh channel join ORG                        ORG's admin: block 0 fetched from the orderer,
#                                                      ORG's peer joined
#   network.sh deploy [CHAINCODE...]                   (re)deploy changed chaincode servers, each
#                                                      peer org's own (default: oracle, planner and
#                                                      any deployed before; probe only when named)
#                                                      ($SKILLCHAIN_CHAINCODE_DIR: servers built elsewhere)
#   network.sh build                                   the Rust programs the network runs, in cargo's
#                                                      $SKILLCHAIN_CARGO_PROFILE (up builds them too)
# and on a running network:
#   network.sh shell ORG NAME                          a shell as ORG/NAME with the peer CLI set up
#                                                      (env.sh) on ORG's host (--hosts: in its
#                                                      namespace, where the host names resolve);
#                                                      not on a terminal, it runs its stdin
#   network.sh providers                               the paper's four LLM providers registered,
#                                                      one oracle node each (oracle1–oracle4): in
#                                                      committee mode an intent needs at least one
#   network.sh link HOST|all latency MS [JITTER] | bandwidth KB/S | cut | heal | clear | show
#                                                      the links into a host (--links toxiproxy)
#   network.sh down                                    stop what up started, remove its state
#   network.sh status                                  what runs, what is committed
#   network.sh leader                                  the orderer leading consensus now, and
#                                                      its host ("NODE HOST"; nothing mid-election)
#   network.sh org add|remove fleet2 [--signers ORG,...]
#                                                      a second robot vendor (Fleet2MSP) joins the
#                                                      running channel: its own CA, peer and
#                                                      identities, its MSP definition handed over
#                                                      in exchange/fleet2/, a config update signed
#                                                      by every org's admin (--signers: fewer; the
#                                                      policy needs a MAJORITY), the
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

# The paper's fleet (crates/plan/catalog/skillchain-rtd.json), registered by the fleet admin.
register_fleet() {
  local robot type
  "$(cargo_bin skillchain)" robots register \
    --catalog "$REPO_DIR/crates/plan/catalog/skillchain-rtd.json" \
    --connection "$(user_dir fleet admin)/connection.json" >>"$(log_file fleet-registration)" 2>&1 ||
    { tail -n 5 "$(log_file fleet-registration)" >&2; fail "the fleet could not be registered (log: $(log_file fleet-registration))"; }
  sed 's/^/  /' "$(log_file fleet-registration)"
}

# The contracts' roster of member orgs (planner GetRoster; its rules: crates/api/src/roster.rs),
# changed through `skillchain members` as each org's admin. A vendor (VENDOR_ORGS) is on it as
# a robot vendor.
roster_member() { if [[ $VENDOR_ORGS == *" $1 "* ]]; then echo "${MSP_OF[$1]}:vendor"; else echo "${MSP_OF[$1]}"; fi; }
members_as() {
  local org=$1; shift
  "$(cargo_bin skillchain)" members "$@" --connection "$(user_dir "$org" admin)/connection.json" 2>&1
}

# Founded at up with the orgs then on the channel: proposed by the fleet's admin, approved by
# every other org's.
found_roster() {
  local orgs org out
  orgs=$(for org in "${!MSP_OF[@]}"; do
    [ "$org" = orderer ] || joinable_orgs | grep -qx "$org" || echo "$org"; done | sort)
  # shellcheck disable=SC2046  # one member a word
  out=$(members_as fleet found $(for org in $orgs; do roster_member "$org"; done)) ||
    fail "the fleet's admin could not propose the roster: $out"
  for org in $orgs; do
    [ "$org" = fleet ] && continue
    out=$(members_as "$org" approve founding) || fail "$org's admin could not approve the roster: $out"
  done
  grep -q '^in effect' <<<"$out" || fail "the roster is not in effect after every founding org approved: $out"
  echo "  $out"
}

# `members admit|retire MSP`, proposed by the first of orgs $2... and approved by the others
# until it is in effect; what it still needs when they are not enough (say it and go on: the
# channel change is made, the contracts' change waits for the orgs that must approve it).
change_roster() {
  local change=$1 subject=$2 first=$3 org out; shift 3
  out=$(members_as "$first" $change) || fail "$first's admin could not propose to $change: $out"
  for org in "$@"; do
    grep -q '^in effect' <<<"$out" && break
    out=$(members_as "$org" approve "$subject") || fail "$org's admin could not approve the change about $subject: $out"
  done
  echo "  $out"
  grep -q '^in effect' <<<"$out" ||
    echo "  the contracts' roster change waits: an admin of each org it needs runs \`skillchain members approve $subject\` (skillchain members shows what it needs)"
}

# A change of the oracle committee: `skillchain oracle ARGS…` proposed as the oracle org's admin,
# in effect once the users' admin approves the subject $2 (`mode`, `provider:NAME`); log $1.
committee_change() {
  local log=$1 subject=$2; shift 2
  { "$(cargo_bin skillchain)" oracle "$@" --connection "$(user_dir oracle admin)/connection.json" &&
    "$(cargo_bin skillchain)" oracle approve "$subject" --connection "$(user_dir users admin)/connection.json"; } >>"$(log_file "$log")" 2>&1
}

# The oracle mode requests are submitted under (SetOracleMode, proposed by the oracle org's
# admin, approved by the users'). In committee mode the providers registered next
# (RegisterOracle) form each request's committee, one provider per oracle node.
set_oracle_mode() {
  committee_change oracle-mode mode mode "$1" ||
    { tail -n 5 "$(log_file oracle-mode)" >&2; fail "the oracle mode could not be set (log: $(log_file oracle-mode))"; }
  sed 's/^/  /' "$(log_file oracle-mode)"
}

# Nothing of the state folder for anyone but its owner, whatever mode a tool gave a file.
make_private() { chmod -R go-rwx "$NET"; }

# Stops nodes $@ that run (by pid), in the order given.
stop_nodes() {
  local n t
  for n in "$@"; do
    running_pid "$n" >/dev/null || continue
    t=$SECONDS
    stop_node "$n"
    echo "  stopped $n ($((SECONDS - t)) s)"
  done
}
# shellcheck disable=SC2046  # one node a word
stop_all() { stop_nodes $(all_nodes | tac); }

# Starts the nodes of this network placed on machine $1 (topology's host=) that do not run, their
# orgs initialised (org init): its CA, orderers and peers (their launchers written from their
# org's material), chaincode servers once deployed.
host_up() {
  local h=$1 n
  write_fabric_config
  for n in $(nodes_on "$h"); do
    if running_pid "$n" >/dev/null; then echo "  $n: runs already"; continue; fi
    case "${KIND[$n]}" in
      orderer|peer) write_launcher "$n" ;;
      chaincode) [ -f "${STATE[$n]}/run.sh" ] || { echo "  $n: not deployed (network.sh deploy $(chaincode_of "$n") starts it)"; continue; } ;;
    esac
    start_node "$n" "$(node_listen "$n")"
    echo "  $n: started (pid $(running_pid "$n"))"
  done
}

# shellcheck disable=SC2046
host_down() { stop_nodes $(nodes_on "$1" | tac); }

check_batch_timeout() {
  [[ "$1" =~ ^[0-9]+(ms|s)$ ]] || fail "--batch-timeout '$1': give milliseconds or seconds, e.g. 100ms or 2s"
}

cmd_up() {
  local batch_timeout=100ms mode=raft orderers="" request_timeout=600 hosts=0 links=direct oracle_mode=committee providers=0 args=("$@")
  while [ $# -gt 0 ]; do
    case "$1" in
      --bft) mode=bft ;;
      --orderers) [ $# -gt 1 ] || fail "--orderers needs a number (e.g. 3)"; orderers=$2; shift ;;
      --hosts) hosts=1 ;;
      --links) [ "${2:-}" = toxiproxy ] || fail "--links takes toxiproxy (the default: hosts linked directly)"; links=$2; shift ;;
      --oracle-mode) case "${2:-}" in committee|report) oracle_mode=$2; shift ;; *) fail "--oracle-mode takes committee (the default) or report" ;; esac ;;
      --batch-timeout) [ $# -gt 1 ] || fail "--batch-timeout needs a duration (e.g. 100ms, 2s)"; batch_timeout=$2; shift ;;
      --request-timeout) [ $# -gt 1 ] || fail "--request-timeout needs whole seconds (e.g. 600)"; request_timeout=$2; shift ;;
      --providers) providers=1 ;;
      *) fail "up: unknown option '$1' (--bft, --orderers N, --hosts, --links toxiproxy, --oracle-mode committee|report, --providers, --batch-timeout DURATION, --request-timeout SECONDS)" ;;
    esac
    shift
  done
  [ "$links" = direct ] || [ "$hosts" = 1 ] || fail "--links toxiproxy routes the links between hosts: it needs --hosts"
  check_batch_timeout "$batch_timeout"
  [ -z "$orderers" ] || check_orderers "$orderers" "$mode"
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
    [ -z "$orderers" ] || echo "$orderers" >"$NET/orderers"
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
  # The steps an org's admins take on their own machines (docs/deploy.md), one after the other.
  local org h
  for org in "${FOUNDERS[@]}"; do
    phase "org init $org: $(ca_of "$org"), identities (identities.conf) in crypto/$org; its hand-over in exchange/$org"
    org_init "$org"
  done
  make_private
  # shellcheck disable=SC2046  # one node a word
  for h in $(hosts_of $(all_nodes)); do
    phase "host up $h"
    host_up "$h"
  done
  phase "channel create: $CHANNEL from the exchange folders, $(nodes_of orderer | wc -l) orderer(s) ($mode, BatchTimeout $batch_timeout) joined"
  channel_create "$batch_timeout"
  for org in $(peer_orgs); do
    phase "channel join $org: block 0 from the orderer, $(org_nodes_of peer "$org" | tr '\n' ' ')joined"
    channel_join "$org"
  done
  make_private
  phase "chaincodes (ccaas, endorsement $(endorsement_policy))"
  deploy_chaincodes
  wait_for_discovery $(deployed_chaincodes)
  phase "the contracts' roster: $(for o in fleet users oracle; do roster_member "$o"; done | tr '\n' ' ')approved by each"
  build_programs -q || fail "the skillchain CLI did not build (bash fabric-network/network.sh build shows why)"
  found_roster
  phase "the paper's fleet"
  register_fleet
  phase "the oracle: $oracle_mode mode"
  set_oracle_mode "$oracle_mode"
  if [ "$providers" = 1 ]; then
    phase "the paper's four providers"
    register_providers
  fi
  trap - EXIT
  phase "up: $(nodes_of orderer | wc -l) orderer(s) ($mode), $(nodes_of peer | tr '\n' ' ')on channel $CHANNEL; state in $NET"
  print_hints "$providers"
}

# What to do next: each `try:` line a command that works pasted into the shell up ran in, from
# the clone's root, and each `  $ ` line under it one to type in the shell that command opens
# (tests/live/network.sh runs them all). The peer CLI goes through `shell`, on the org's host
# with --hosts, where the host names resolve.
print_hints() {
  if [ "$1" = 0 ]; then
    echo "  no LLM provider is registered yet: in committee mode an intent is refused until the oracle admin registers one"
    echo "  try: bash fabric-network/network.sh providers      # the paper's four, one oracle node each (or up --providers)"
  fi
  echo "  try: bash fabric-network/network.sh shell users user1      # a shell as user1 on the users' host, the peer CLI set up; in it:"
  echo "    \$ peer chaincode query -C $CHANNEL -n planner -c '{\"function\":\"GetCatalog\",\"Args\":[]}'"
  echo "    \$ peer chaincode invoke \$SKILLCHAIN_ORDERER_ARGS \$SKILLCHAIN_PEER_ARGS --waitForEvent -C $CHANNEL -n oracle -c '{\"function\":\"SubmitIntent\",\"Args\":[\"Weld these two plates\"]}'"
  echo "  the intent stays PENDING until oracle daemons plan it: bash scripts/demo.sh -- --keep runs them, the robots and 30 intents"
}

# The paper's four providers and models, one oracle node each (oracle1–oracle4), registered by
# the oracle org's admin and approved by the users': in committee mode each node then asks only its own provider. The
# live tests' stand-ins answer under these names (tests/live/src/pipeline.rs, PROVIDERS).
PAPER_PROVIDERS=(claude=anthropic/claude-sonnet-4.5 gemini=google/gemini-2.5-flash gpt=openai/gpt-4o-mini mistral=mistralai/mistral-large)
register_providers() {
  local provider n=0
  for provider in "${PAPER_PROVIDERS[@]}"; do
    n=$((n + 1))
    committee_change providers "provider:${provider%%=*}" register "oracle$n" "${provider%%=*}" "${provider#*=}" ||
      { tail -n 5 "$(log_file providers)" >&2; fail "provider ${provider%%=*} could not be registered for oracle$n (log: $(log_file providers))"; }
  done
  echo "  ${PAPER_PROVIDERS[*]%%=*} on oracle1–oracle$n"
}

cmd_providers() {
  [ $# -eq 0 ] || fail "providers takes no arguments: it registers the paper's four providers on oracle1–oracle4"
  [ -d "$NET" ] || fail "no network in $NET: network.sh up first"
  build_programs -q || fail "the skillchain CLI did not build (bash fabric-network/network.sh build shows why)"
  register_providers
}

# A shell as identity ORG/NAME with the peer CLI set up (env.sh), where ORG's programs run: on
# hosts in ORG's namespace (where the host names resolve), else right here. Interactive on a
# terminal; otherwise it runs the commands on its standard input.
cmd_shell() {
  [ $# -eq 2 ] || fail "usage: network.sh shell ORG NAME   (e.g. shell users user1, shell fleet admin)"
  local org=$1 who=$2 prefix=() env_sh="$FN_DIR/env.sh"
  [ -d "$NET" ] || fail "no network in $NET: network.sh up first"
  # env.sh checks the org and the identity, and names what exists when one is wrong.
  ( . "$env_sh" "$org" "$who" 2>/dev/null ) || { . "$env_sh" "$org" "$who"; exit 1; }
  if on_hosts; then
    local host
    host=$(awk -v org="$org" '$1 == org { print $2 }' "$NET/org-hosts")
    [ -n "$host" ] || fail "org $org has no host in $NET/org-hosts"
    prefix=(ip netns exec "$host")
  fi
  if [ -t 0 ]; then
    local rc="$NET/shell.rc"
    # shellcheck disable=SC2016  # $PS1 is the shell's own
    printf '[ -f ~/.bashrc ] && . ~/.bashrc\n. %q %q %q\nPS1="(%s@%s) $PS1"\n' "$env_sh" "$org" "$who" "$who" "$org" >"$rc"
    exec "${prefix[@]}" bash --rcfile "$rc" -i
  fi
  # shellcheck disable=SC2016  # expanded by the shell started
  exec "${prefix[@]}" bash -c '. "$0" "$1" "$2" && exec bash -s' "$env_sh" "$org" "$who"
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
      printf '  %-15s %-9s running  pid %-7s %s%s\n' "$n" "${KIND[$n]}" "$pid" "${HOST[$n]}:${PORT[$n]}" \
        "$([ "${KIND[$n]}" != chaincode ] || echo "  binary sha256 $(server_binary_hash "$n"), source $(server_source "$n")")"
    else
      printf '  %-15s %-9s stopped\n' "$n" "${KIND[$n]}"
    fi
  done
  running_pid "$(gateway_peer_of fleet)" >/dev/null || return 0
  local dir; dir=$(mktemp -d)
  config_fetch fleet "$dir"
  echo "channel $CHANNEL: height $(channel_height fleet) blocks; application orgs: $(application_orgs "$dir" | tr '\n' ' ')"
  echo "a chaincode definition needs the approval of: $(lifecycle_msps "$dir" | tr '\n' ' ')"
  rm -rf "$dir"
  local cc def hashes
  for cc in $(chaincodes); do
    def=$(committed_definition "$cc")
    if [ -n "$def" ]; then
      echo "  chaincode $cc: version ${def% *}, sequence ${def#* }"
    else
      echo "  chaincode $cc: not committed"
    fi
    # Each org runs its own server: shown when they do not run the same build.
    hashes=$(for n in $(servers_of "$cc"); do if running_pid "$n" >/dev/null; then echo "$n $(server_binary_hash "$n")"; fi; done)
    [ "$(awk '{print $2}' <<<"$hashes" | sort -u | wc -l)" -le 1 ] ||
      echo "  chaincode $cc: the orgs' servers run different builds: $(tr '\n' ' ' <<<"$hashes")"
  done
}

# The binary chaincode server $1 runs (its process's own, which its launcher execs); its SHA-256
# (16 hex digits) and the commit it was built from (deploy.sh records it beside the binary).
server_binary() {
  local pid; pid=$(running_pid "$1") && readlink "/proc/$pid/exe" ||
    sed -n 's/^exec .*"\([^"]*\)"$/\1/p' "${STATE[$1]}/run.sh"
}
server_binary_hash() { sha256sum "$(server_binary "$1")" 2>/dev/null | cut -c1-16 || echo "unknown (no binary at $(server_binary "$1"))"; }
server_source() { cat "$(server_binary "$1").source" 2>/dev/null || echo unknown; }

cmd_deploy() {
  require_binaries
  running_pid "$(gateway_peer_of fleet)" >/dev/null || fail "the network is not up (network.sh up)"
  phase "chaincodes (ccaas, endorsement $(endorsement_policy))"
  deploy_chaincodes "$@"
  make_private
  # shellcheck disable=SC2046  # one chaincode a word
  wait_for_discovery $(deployed_chaincodes)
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

cmd_org() {
  case "${1:-}" in
    init) shift; cmd_org_init "$@" ;;
    add|remove) cmd_org_change "$@" ;;
    *) fail "usage: network.sh org init ORG [--bft] [--orderers N] | org add|remove ORG [--signers ORG,ORG...]" ;;
  esac
}

# A founding org's own step, on its own host: `org init ORG [--bft] [--orderers N]` (the orderer
# org's choice of consensus and of how many orderers, recorded for the steps after it).
cmd_org_init() {
  local usage="usage: network.sh org init ORG [--bft] [--orderers N]   (ORG: ${FOUNDERS[*]}; --bft, --orderers: orderer only)"
  local org=${1:-} mode=raft orderers=""
  [ $# -ge 1 ] || fail "$usage"
  shift
  while [ $# -gt 0 ]; do
    [ "$org" = orderer ] || fail "org init: $1 is the orderer org's choice (network.sh org init orderer $1)"
    case "$1" in
      --bft) mode=bft ;;
      --orderers) [ $# -gt 1 ] || fail "--orderers needs a number (e.g. 3)"; orderers=$2; shift ;;
      *) fail "org init: unknown option '$1' ($usage)" ;;
    esac
    shift
  done
  [ -z "$orderers" ] || check_orderers "$orderers" "$mode"
  if joinable_orgs | grep -qx "$org"; then
    fail "org init: $org joins the running channel: network.sh org add $org (its own step is that command's first)"
  fi
  [[ " ${FOUNDERS[*]} " == *" $org "* ]] || fail "org init: unknown org '$org': one of ${FOUNDERS[*]}"
  [ ! -e "$(org_dir "$org")" ] || fail "org init: $org was initialised already ($(org_dir "$org")); network.sh down to start over"
  require_binaries
  mkdir -p "$NET/logs" "$NET/pids"
  if [ "$org" = orderer ]; then
    echo "$mode" >"$NET/consensus"
    [ -z "$orderers" ] || echo "$orderers" >"$NET/orderers"
  fi
  phase "org init $org: $(ca_of "$org"), identities (identities.conf) in $(org_dir "$org")"
  org_init "$org"
  make_private
  phase "org init $org: its hand-over in $(exchange_dir "$org") (no key)$([ "$org" = orderer ] || echo ": send it to the orderer org's admin")"
}

# `host up|down HOST`: the nodes of this network on machine HOST, started or stopped (by pid).
cmd_host() {
  local usage action=${1:-} h=${2:-} n running=0 stopped=0
  usage="usage: network.sh host up|down HOST   (HOST: one of $(hosts_list | paste -sd ' '))"
  case "$action" in up|down) ;; *) fail "$usage" ;; esac
  [ $# -eq 2 ] || fail "$usage"
  all_topology_hosts | grep -qx "$h" || fail "host $action: no host '$h' in $TOPOLOGY ($usage)"
  [ -n "$(nodes_on "$h")" ] || fail "host $action: $h runs none of this network's nodes now (orderers past the first N: org init orderer --orderers N; when=joined ones: network.sh org add ORG)"
  for n in $(nodes_on "$h"); do
    if running_pid "$n" >/dev/null; then running=$((running + 1)); else stopped=$((stopped + 1)); fi
  done
  if [ "$action" = up ]; then
    [ "$stopped" -gt 0 ] || fail "host up: everything on $h runs already (network.sh host down $h first)"
    for n in $(nodes_on "$h"); do
      [ "${NODE_ORG[$n]}" = - ] || [ -e "$(exchange_dir "${NODE_ORG[$n]}")" ] ||
        fail "host up $h: ${NODE_ORG[$n]} of $n is not initialised (network.sh org init ${NODE_ORG[$n]} first)"
    done
    require_binaries
    phase "host up $h"
    host_up "$h"
  else
    [ "$running" -gt 0 ] || fail "host down: nothing on $h runs (network.sh host up $h)"
    phase "host down $h"
    host_down "$h"
  fi
}

# `channel create [--batch-timeout DURATION]` (the orderer org's admin) and `channel join ORG`
# (a founding peer org's admin).
cmd_channel() {
  local usage="usage: network.sh channel create [--batch-timeout DURATION] | channel join ORG"
  case "${1:-}" in
    create) shift; cmd_channel_create "$@" ;;
    join) [ $# -eq 2 ] || fail "$usage"; cmd_channel_join "$2" ;;
    *) fail "$usage" ;;
  esac
}

cmd_channel_create() {
  local batch_timeout=100ms org o
  case "$#:${1:-}" in
    0:) ;;
    2:--batch-timeout) batch_timeout=$2 ;;
    *) fail "usage: network.sh channel create [--batch-timeout DURATION]" ;;
  esac
  check_batch_timeout "$batch_timeout"
  [ ! -f "$(genesis_block)" ] || fail "channel create: $CHANNEL exists already (its genesis block: $(genesis_block)); network.sh down to start over"
  for org in "${FOUNDERS[@]}"; do
    [ -f "$(exchange_dir "$org")/${MSP_OF[$org]}.json" ] ||
      fail "channel create: no hand-over of $org in $(exchange_dir "$org") (network.sh org init $org on its host, then copy its exchange folder here)"
  done
  for o in $(nodes_of orderer); do
    running_pid "$o" >/dev/null || fail "channel create: $o does not run (network.sh host up $(node_host "$o"))"
  done
  require_binaries
  phase "channel create: $CHANNEL from the exchange folders, $(nodes_of orderer | wc -l) orderer(s) ($(consensus), BatchTimeout $batch_timeout) joined"
  channel_create "$batch_timeout"
  make_private
}

cmd_channel_join() {
  local org=$1 p height
  if joinable_orgs | grep -qx "$org"; then fail "channel join: $org joins the running channel with network.sh org add $org"; fi
  peer_orgs | grep -qx "$org" || fail "channel join: '$org' runs no peer: one of $(peer_orgs | paste -sd ' ')"
  [ -f "$(genesis_block)" ] || fail "channel join: $CHANNEL is not created yet (network.sh channel create)"
  for p in $(org_nodes_of peer "$org"); do
    running_pid "$p" >/dev/null || fail "channel join: $p does not run (network.sh host up $(node_host "$p"))"
  done
  height=$(channel_height "$org")
  [ -z "$height" ] || fail "channel join: the peer of $org is on $CHANNEL already ($height blocks)"
  phase "channel join $org: block 0 from the orderer, $(org_nodes_of peer "$org" | tr '\n' ' ')joined"
  channel_join "$org"
  make_private
}

# An org joining the running channel, or leaving it: `org add|remove ORG [--signers ORG,...]`.
# ORG is one whose nodes topology.conf marks when=joined (fleet2). --signers: whose admins sign the
# config update (default: as many of the channel's application orgs as its Admins policy,
# MAJORITY, requires; the tests give too few to see the orderer refuse it).
cmd_org_change() {
  local usage="usage: network.sh org add|remove ORG [--signers ORG,ORG...]"
  local action=${1:-} org=${2:-} signers="" n
  shift 2 || fail "$usage"
  while [ $# -gt 0 ]; do
    case "$1" in
      --signers) [ $# -gt 1 ] || fail "--signers needs orgs, e.g. fleet,users"; signers=${2//,/ }; shift ;;
      *) fail "org: unknown option '$1' ($usage)" ;;
    esac
    shift
  done
  joinable_orgs | grep -qx "$org" || fail "org $action: '$org' has no when=joined nodes in $TOPOLOGY (orgs that may join: $(joinable_orgs | tr '\n' ' '))"
  for n in $signers; do
    [ -n "${MSP_OF[$n]:-}" ] && [ "$n" != orderer ] && [ "$n" != "$org" ] || fail "--signers: '$n' is not an application org of the channel"
  done
  require_binaries
  running_pid "$(gateway_peer_of fleet)" >/dev/null || fail "the network is not up (network.sh up)"
  "org_$action" "$org" "$signers"
}

# The signer orgs of a change of the Application group whose config is in DIR: $2 if given,
# else every application org of the channel (those this script holds admins of). The policy
# needs only a MAJORITY, but a member admitted or removed without one org asked is that org's
# loss (it could be the users'), so by default every org signs; --signers picks fewer.
config_signers() {
  local dir=$1 given=$2 msp org
  [ -z "$given" ] || { echo "$given"; return; }
  for msp in $(application_orgs "$dir"); do
    for org in "${!MSP_OF[@]}"; do
      if [ "${MSP_OF[$org]}" = "$msp" ]; then echo "$org"; fi
    done
  done | tr '\n' ' '
}

# Org $1 joins: its own step (its CA, keys and identities in its own folder; what it hands to the
# channel's admins written to the exchange folder), then the channel's admins' config update, its
# peer joined, the chaincodes approved by it and committed again with a policy that includes it.
org_add() {
  local org=$1 signers=$2 msp=${MSP_OF[$1]} ex dir p h
  ! org_joined "$org" || fail "org add: $org has joined already (network.sh org remove $org first)"
  dir=$NET/config-updates/add-$org; ex=$(exchange_dir "$org")
  trap 'echo "network.sh: org add '"$org"' failed before the channel changed; removing what it made of '"$org"'" >&2; org_forget '"$org"' >&2' EXIT
  mkdir -p "$NET/orgs"; : >"$NET/orgs/$org"
  write_org_hosts
  phase "$org's own step (org init): its CA, peer and identities in $(org_dir "$org"); what it hands over in $ex"
  org_init "$org"
  make_private
  config_fetch fleet "$dir"
  signers=$(config_signers "$dir" "$signers")
  phase "the channel's admins: $msp into the Application group, signed by the admins of $(msp_list $signers)"
  # Its peer's approval joins the others' in what a chaincode definition needs (lifecycle_rule).
  jq --arg msp "$msp" --slurpfile org "$ex/$msp.json" --argjson lifecycle "$(lifecycle_policy_json $(peer_msps))" \
    '.channel_group.groups.Application.groups[$msp] = $org[0]
     | .channel_group.groups.Application.policies.LifecycleEndorsement.policy = $lifecycle' \
    "$dir/config.json" >"$dir/modified.json"
  # shellcheck disable=SC2086  # one org a word
  config_update "$dir" $signers
  trap 'echo "network.sh: org add '"$org"' failed after '"$msp"' joined the channel; network.sh org remove '"$org"' or down" >&2' EXIT
  phase "$org's peer joins from block 0, fetched from the orderer by $org's admin (host up, channel join)"
  # shellcheck disable=SC2046  # one node a word
  for h in $(hosts_of $(org_nodes_of peer "$org")); do host_up "$h"; done
  channel_join "$org"
  for p in $(org_nodes_of peer "$org"); do wait_caught_up "$p"; done
  phase "chaincodes: $org installs and approves; definitions committed again (endorsement $(endorsement_policy))"
  deploy_chaincodes
  make_private
  wait_for_discovery $(deployed_chaincodes)
  phase "the contracts' roster: admit $(roster_member "$org"), proposed and approved by the admins of $(msp_list $signers)"
  # shellcheck disable=SC2086  # one org a word
  change_roster "admit ${MSP_OF[$org]}$([[ $VENDOR_ORGS == *" $org "* ]] && echo " --vendor")" "$msp" $signers
  trap - EXIT
  phase "org add: $msp is on channel $CHANNEL ($(nodes_of peer | tr '\n' ' ')); its identities: $(org_dir "$org")/users"
}

# Org $1 leaves: the config update removing it from the Application group, the chaincode
# definitions committed again with the policy without it, its nodes stopped and its state removed.
org_remove() {
  local org=$1 signers=$2 msp=${MSP_OF[$1]} dir others
  org_joined "$org" || fail "org remove: $org has not joined (network.sh org add $org)"
  dir=$NET/config-updates/remove-$org
  config_fetch fleet "$dir"
  signers=$(config_signers "$dir" "$signers")
  # Off the contracts' roster first, while its robots can still be handed over: its steps go
  # back to the other vendors' robots.
  others=$(tr ' ' '\n' <<<"$signers" | grep -vx "$org" | tr '\n' ' ')
  phase "the contracts' roster: retire $msp, proposed and approved by the admins of $(msp_list $others)"
  if members_as fleet | grep -q "│ $msp "; then
    # shellcheck disable=SC2086  # one org a word
    change_roster "retire $msp" "$msp" $others
  else
    echo "  $msp is not on the roster (its admission never took effect): nothing to retire"
  fi
  phase "the channel's admins: $msp out of the Application group, signed by the admins of $(msp_list $signers)"
  jq --arg msp "$msp" --argjson lifecycle "$(lifecycle_policy_json $(peer_msps | grep -vx "$msp"))" \
    'del(.channel_group.groups.Application.groups[$msp])
     | .channel_group.groups.Application.policies.LifecycleEndorsement.policy = $lifecycle' \
    "$dir/config.json" >"$dir/modified.json"
  # shellcheck disable=SC2086
  config_update "$dir" $signers
  org_forget "$org"
  phase "chaincodes: definitions committed again (endorsement $(endorsement_policy))"
  deploy_chaincodes
  wait_for_discovery $(deployed_chaincodes)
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

# Stops org $1's nodes (by pid) and removes its state: its folder, its nodes', its secrets, what it
# handed over, its mark as joined.
org_forget() {
  local org=$1 n
  for n in $(org_nodes_of chaincode "$org") $(org_nodes_of peer "$org" | tac) $(org_nodes_of ca "$org"); do
    stop_node "$n"
    rm -rf "${STATE[$n]}"
    rm -f "$NET/secrets/$n".*
  done
  rm -rf "$(org_dir "$org")" "$(exchange_dir "$org")" "$NET/secrets/$org".*
  rm -f "$NET/orgs/$org"
  write_org_hosts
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
  start_node "$1" "$(node_listen "$1")"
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
  deploy) shift; cmd_deploy "$@" ;;
  enroll) shift; cmd_enroll "$@" ;;
  logs) shift; cmd_logs "$@" ;;
  start) shift; cmd_start "$@" ;;
  stop) shift; cmd_stop "$@" ;;
  render) shift; cmd_render "$@" ;;
  exec) shift; cmd_exec "$@" ;;
  link) shift; cmd_link "$@" ;;
  org) shift; cmd_org "$@" ;;
  host) shift; cmd_host "$@" ;;
  channel) shift; cmd_channel "$@" ;;
  build) shift; [ $# -eq 0 ] || fail "build takes no arguments ($SKILLCHAIN_CARGO_PROFILE or release: the profile)"; build_programs ;;
  providers) shift; cmd_providers "$@" ;;
  shell) shift; cmd_shell "$@" ;;
  # The usage: the comment at the top of this file.
  *) awk 'NR > 1 && !/^#/ { exit } NR > 1' "$0" | sed 's/^# \{0,1\}//'; [ -z "${1:-}" ] || exit 2 ;;
esac
