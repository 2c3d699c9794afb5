#!/usr/bin/env bash
# One life of a real network, checked from the outside with the peer CLI:
#   tests/live/network.sh raft|bft [--orderers N] [--hosts [--links toxiproxy]] [-- COMMAND...]
# brings the network up (`--bft`: four SmartBFT orderers; `--orderers N`: the topology's first N
# orderers, `network.sh up --orderers`; `--hosts`: every host of the topology
# in a network namespace of its own, reached by name only; `--links toxiproxy`: every link into
# a host through Toxiproxy), checks that every hint up printed works pasted where it was printed
# (in the machine's own namespaces, from the clone's root), checks as a Fabric user would that
# the catalog reads the same from both orgs and that an intent commits, runs COMMAND against it
# (the Rust end-to-end tests; on hosts where the host names resolve), then takes it down and
# checks that no process it started still runs (and, on hosts, that no namespace, veth, bridge or
# hosts file is left).
set -euo pipefail
cd "$(dirname "$0")/../.."
usage="usage: tests/live/network.sh raft|bft [--orderers N] [--hosts [--links toxiproxy]] [-- COMMAND...]"
mode=${1:?$usage}; shift
hosts=0 links=() orderers=()
[ "${1:-}" = --orderers ] && { orderers=(--orderers "${2:?$usage}"); shift 2; }
[ "${1:-}" = --hosts ] && { hosts=1; shift; }
[ "$hosts" = 1 ] && [ "${1:-}" = --links ] && { links=(--links "${2:?$usage}"); shift 2; }
[ "${1:-}" = -- ] && shift
NET=${SKILLCHAIN_NETWORK_DIR:?set SKILLCHAIN_NETWORK_DIR to the state folder the test network may use}
# The network scripts' helpers, for `alive PID` (running, not a zombie), and the hosts' (lib/hosts.sh).
. fabric-network/lib/common.sh
. fabric-network/lib/hosts.sh
. fabric-network/lib/links.sh
# exposed_secrets DIR: the network's secrets that anyone but their owner could read.
. tests/live/secrets.sh
. tests/live/argv-check.sh
step() { printf '\n--- live network (%s): %s\n' "$mode" "$*"; }
fail() { echo "FAILED ($mode): $*" >&2; exit 1; }

# Requests expire after 30 s, so that a test can watch one expire (tests/live/tests/providers.rs).
up_flags=(--request-timeout 30)
[ "$mode" = bft ] && up_flags+=(--bft)
up_flags+=("${orderers[@]}")
[ "$hosts" = 1 ] && up_flags+=(--hosts "${links[@]}")
trap 'bash fabric-network/network.sh down >/dev/null 2>&1 || true' EXIT
# Every hint up printed, pasted where it was printed (this shell: on hosts the machine's own
# namespaces, not the view below) from the clone's root: each `try:` line in a fresh shell, with
# the `  $ ` lines under it typed into what it opens. One that fails fails the run.
run_hints() {
  local line try="" typed=() n=0
  run_hint() {
    [ -n "$try" ] || return 0
    local out
    out=$( { echo 'set -e'; printf '%s\n' "${typed[@]}"; } | bash -c "$try" 2>&1) ||
      fail "the hint '$try' fails where it is printed (typed into it: ${typed[*]}): $out"
    echo "ok: $try (and ${#typed[@]} typed into it)"
    n=$((n + 1)); try=""; typed=()
  }
  while IFS= read -r line; do
    case "$line" in
      "  try: "*) run_hint; try=${line#  try: } ;;
      "    \$ "*) [ -n "$try" ] || fail "'$line' follows no try: line"; typed+=("${line#    \$ }") ;;
    esac
  done <"$1"
  run_hint
  [ "$n" -gt 0 ] || fail "up printed no hint"
}
if [ "${SKILLCHAIN_LIVE_NETWORK_UP:-}" != "$NET" ]; then
  step "network.sh up ${up_flags[*]}"
  t=$SECONDS
  printed=$(mktemp)
  bash fabric-network/network.sh up "${up_flags[@]}" | tee "$printed"
  echo "up took $((SECONDS - t)) s"
  step "committee mode, up's default, and no provider yet; every hint up printed works where it was printed"
  out=$(bash fabric-network/network.sh exec -- "$(cargo_bin skillchain)" oracle --connection "$(user_dir oracle admin)/connection.json") ||
    fail "skillchain oracle failed: $out"
  grep -q '^committee mode: ' <<<"$out" || fail "network.sh up did not leave committee mode: $out"
  grep -q '(no node registered yet, ' <<<"$out" && grep -q '^no providers registered' <<<"$out" ||
    fail "a fresh network has providers registered: $out"
  grep -q 'try: bash fabric-network/network.sh providers' "$printed" || fail "up did not say how to register a provider"
  run_hints "$printed"
  rm -f "$printed"
  # On hosts the rest of this script and COMMAND see the host names ($NET/hosts over /etc/hosts)
  # in a mount namespace of their own, made now that the hosts' namespaces exist.
  [ "$hosts" = 0 ] || SKILLCHAIN_LIVE_NETWORK_UP=$NET in_hosts_view bash "$0" "$mode" "${orderers[@]}" --hosts "${links[@]}" -- "$@"
fi
load_topology
if [ "$hosts" = 1 ]; then
  mount_hosts_view
  step "every node listens on its host's address, by name, not on loopback"
  on_own_host() {
    local n=$1 want; want=$(host_address "${HOST[$n]}")
    [ "$(getent hosts "${HOST[$n]}" | cut -d' ' -f1)" = "$(address_for "${HOST[$n]}" -)" ] || fail "${HOST[$n]} does not resolve to $(address_for "${HOST[$n]}" -)"
    ip netns exec "${HOST[$n]}" ss -Htln "sport = :${PORT[$n]}" | grep -q "$want:${PORT[$n]}" ||
      fail "$n does not listen on $want:${PORT[$n]} in namespace ${HOST[$n]}: $(ip netns exec "${HOST[$n]}" ss -Htln)"
    # In the root namespace only Toxiproxy may (--links toxiproxy), at the host's second address.
    ! ss -Htln "sport = :${PORT[$n]}" | grep -v "$(address_for "${HOST[$n]}" -):${PORT[$n]} " | grep -q . ||
      fail "something listens on port ${PORT[$n]} of $n in the root namespace: $(ss -Htln "sport = :${PORT[$n]}")"
    # (A chaincode server's plaintext side behind its TLS front stays on its host's loopback.)
    ! ip netns exec "${HOST[$n]}" ss -Htln "sport = :${PORT[$n]}" | grep -q '127\.0\.0\.1' || fail "$n listens on loopback on ${HOST[$n]}"
  }
  for n in $(nodes_of ca) $(nodes_of orderer) $(nodes_of peer) $(nodes_of chaincode); do
    # (probe's servers run only once deployed, after this check)
    [ "${KIND[$n]}" != chaincode ] || [ -f "${STATE[$n]}/run.sh" ] || continue
    on_own_host "$n"
  done
  for h in $(hosts_list); do
    ! ip -n "$h" route | grep -q default || fail "host $h has a default route"
  done
  echo "$(hosts_list | wc -l) hosts, each node on its own: $(hosts_list | tr '\n' ' ')"
  san=$(openssl x509 -noout -ext subjectAltName -in "$(node_dir "$(gateway_peer_of users)")/tls/server.crt")
  grep -q "DNS:${HOST[$(gateway_peer_of users)]}" <<<"$san" || fail "the TLS certificate of $(gateway_peer_of users) does not name its host: $san"
fi

check_private() {
  local listed
  listed=$(exposed_secrets "$NET") || fail "secrets of the network that others can read (want 0600 files in 0700 folders):
$listed"
  echo "every key, password and CA config under $NET: 0600 in a 0700 folder"
  listed=$(check_argv "$NET") || fail "secrets of the network on command lines, readable by every local user in /proc/PID/cmdline (pass them in files or the environment):
$listed"
  echo "$listed"
  listed=$(check_logs "$NET") || fail "secrets of the network in its logs:
$listed"
  echo "$listed"
}
step "no secret of the network is readable by another user"
check_private

step "the paper's four providers, one oracle node each (up's hint registered them); a second for a node is refused"
skillchain() { "$(cargo_bin skillchain)" "$@" --connection "$(user_dir oracle admin)/connection.json"; }
if out=$(skillchain oracle register oracle1 gemini google/gemini-2.5-flash 2>&1); then
  fail "committee mode let oracle1 serve a second provider: $out"
fi
grep -q 'in committee mode a node serves one provider' <<<"$out" || fail "refusal without its reason: $out"
out=$(skillchain oracle)
echo "$out"
grep -q 'quorum 3 of 4 nodes' <<<"$out" || fail "not a committee of four with quorum 3: $out"

query_catalog() {
  ( . fabric-network/env.sh "$1" "$2" 2>/dev/null
    peer chaincode query -C skillchain -n planner -c '{"function":"GetCatalog","Args":[]}' 2>/dev/null )
}
step "GetCatalog with the peer CLI as user1 and as the fleet admin"
as_user=$(query_catalog users user1)
as_admin=$(query_catalog fleet admin)
[ "$as_user" = "$as_admin" ] || fail "the two orgs' peers answer different catalogs: $as_user / $as_admin"
# The ledger lists robot types in key order; which skill belongs to which type the Rust tests check.
names=$(grep -o '"name":"[A-Za-z]*"' <<<"$as_user" | cut -d'"' -f4 | sort | tr '\n' ' ')
want=$(echo Atlas Navigate Grasp Deposit Vulcan Join Cut Paint Iris ScanQR Measure Photograph | tr ' ' '\n' | sort | tr '\n' ' ')
[ "$names" = "$want" ] || fail "GetCatalog names '$names', not the paper's '$want'"
echo "both orgs: $names"

invoke_intent() {
  ( . fabric-network/env.sh "$1" "$2" 2>/dev/null
    # shellcheck disable=SC2086  # the orderer and peer arguments are several words each
    peer chaincode invoke $SKILLCHAIN_ORDERER_ARGS $SKILLCHAIN_PEER_ARGS --waitForEvent \
      -C skillchain -n oracle -c "{\"function\":\"SubmitIntent\",\"Args\":[\"$3\"]}" 2>&1 )
}
step "SubmitIntent with the peer CLI as user1 (--waitForEvent)"
out=$(invoke_intent users user1 "Weld these two plates") || fail "user1's SubmitIntent failed: $out"
[ "$(grep -c 'committed with status (VALID)' <<<"$out")" = 2 ] || fail "not committed VALID on both peers: $out"
grep -q 'status:200' <<<"$out" || fail "no status 200 in: $out"
id=$(sed -n 's/.*txid \[\([0-9a-f]*\)\].*/\1/p' <<<"$out" | head -n 1)
echo "committed on both peers: request $id"
listed=$( . fabric-network/env.sh fleet admin 2>/dev/null
  peer chaincode query -C skillchain -n oracle -c "{\"function\":\"GetRequest\",\"Args\":[\"$id\"]}" 2>&1 ) ||
  fail "GetRequest $id as the fleet admin failed: $listed"
grep -q '"requester":"user1","requesterMsp":"UsersMSP","status":"PENDING"' <<<"$listed" ||
  fail "the fleet's peer does not show user1's request $id: $listed"

step "SubmitIntent as a robot is refused with the chaincode's message"
if out=$(invoke_intent fleet atlas-1 "Weld these two plates"); then fail "a robot submitted an intent: $out"; fi
grep -q 'only a user of UsersMSP may submit an intent' <<<"$out" || fail "refusal without its reason: $out"
grep '^Error: ' <<<"$out" | head -n 1

step "chaincode servers and operations endpoints take mutual TLS only"
# tls_only NAME URL CA CERT KEY: plaintext gets no HTTP answer, TLS without a client certificate
# gets none, and TLS with one of the node's org gets an answer (any HTTP status).
tls_only() {
  local name=$1 url=$2 ca=$3 cert=$4 key=$5 code
  code=$(curl -s -o /dev/null -w '%{http_code}' --max-time 5 --http2-prior-knowledge "http://${url#https://}") || true
  [ "$code" = 000 ] || fail "$name answered plaintext HTTP ($code)"
  code=$(curl -s -o /dev/null -w '%{http_code}' --max-time 5 --cacert "$ca" "$url") || true
  [ "$code" = 000 ] || fail "$name answered a TLS client without a certificate ($code)"
  code=$(curl -s -o /dev/null -w '%{http_code}' --max-time 5 --cacert "$ca" --cert "$cert" --key "$key" "$url") || true
  [ "$code" != 000 ] || fail "$name did not answer a client with a certificate of its org"
  echo "$name: refuses plaintext and clients without a certificate, answers its org's ($code)"
}
# Each org's servers: its own peer answered; its admin's TLS certificate and a user's enrollment
# certificate, both from the same CA, refused in the handshake (only the org's peers connect).
refused() {
  local name=$1 url=$2 ca=$3 cert=$4 key=$5 code
  code=$(curl -s -o /dev/null -w '%{http_code}' --max-time 5 --cacert "$ca" --cert "$cert" --key "$key" "$url") || true
  [ "$code" = 000 ] || fail "$name answered $cert, a certificate of its org that is not its peer's ($code)"
}
# Whether peer $1 holds a connection to port $2 (in its own host's view: it dials the server).
peer_dials() {
  local view=()
  ! on_hosts || view=(ip netns exec "${HOST[$1]}")
  "${view[@]}" ss -Htnp "dport = :$2" | grep -q "pid=$(running_pid "$1"),"
}
for n in $(nodes_of chaincode); do
  [ -f "${STATE[$n]}/run.sh" ] || continue
  org=${NODE_ORG[$n]}; url="https://${HOST[$n]}:${PORT[$n]}/"; own=$(gateway_peer_of "$org")
  tls_only "chaincode server $n" "$url" "$(org_ca_cert "$org")" "$(node_dir "$own")/tls/server.crt" "$(node_dir "$own")/tls/server.key"
  refused "chaincode server $n" "$url" "$(org_ca_cert "$org")" "$(user_dir "$org" admin)/tls/server.crt" "$(user_dir "$org" admin)/tls/server.key"
  user=$(awk -v org="$org" '$1 == org && $3 == "client" { print $2; exit }' fabric-network/identities.conf)
  refused "chaincode server $n" "$url" "$(org_ca_cert "$org")" "$(user_dir "$org" "$user")/msp/signcerts/cert.pem" "$(user_dir "$org" "$user")/msp/keystore/priv_sk"
  # After GetCatalog and SubmitIntent each peer has dialled its own org's oracle and planner.
  case "$(chaincode_of "$n")" in oracle|planner) peer_dials "$own" "${PORT[$n]}" || fail "$own has no connection to its org's $n" ;; esac
  for p in $(nodes_of peer); do
    [ "$p" = "$own" ] || ! peer_dials "$p" "${PORT[$n]}" || fail "$p, another org's peer, dials $n"
  done
  echo "chaincode server $n: dialled by $own alone; refuses its org's admin and $user"
done
for n in $(nodes_of peer) $(nodes_of orderer) $(nodes_of ca); do
  admin=$(user_dir "${NODE_ORG[$n]}" admin)/tls
  tls_only "operations of $n" "https://${HOST[$n]}:${OPS[$n]}/healthz" "$(org_ca_cert "${NODE_ORG[$n]}")" "$admin/server.crt" "$admin/server.key"
done

# Before COMMAND: after orderer_cut.rs heals a cut SmartBFT leader the ordering service has
# been seen to stop committing a minute later (three runs of three on 2026-12-23, on hosts), and
# a redeploy then times out; COMMAND's tests run on the redeployed chaincode instead.
step "up deployed what the system needs, not the probe; deploy probe adds it, a server per org"
status=$(bash fabric-network/network.sh status)
grep -q '^  chaincode probe: not committed$' <<<"$status" || fail "up committed probe, or status does not say: $status"
out=$(bash fabric-network/network.sh deploy probe) || fail "deploy probe failed: $out"
grep -q '^  probe: committed version .* at sequence 1 ' <<<"$out" || fail "probe was not committed at sequence 1: $out"
for n in $(servers_of probe); do running_pid "$n" >/dev/null || fail "deploy probe did not start $n"; done
echo "probe committed at sequence 1, served by $(servers_of probe | tr '\n' ' ')"
status=$(bash fabric-network/network.sh status)
for n in $(nodes_of chaincode); do
  grep -q "^  $n .* running .* binary sha256 [0-9a-f]\{16\}, source [0-9a-f]\{12\}" <<<"$status" || fail "status does not show the build $n runs: $status"
done
! grep -q 'run different builds' <<<"$status" || fail "the orgs' servers run different builds: $status"
grep "^  planner\." <<<"$status"

step "a chaincode definition needs every peer org's approval: the fleet's alone, dropping the users' check, is not committed"
grep -q "^a chaincode definition needs the approval of: FleetMSP UsersMSP $" <<<"$(bash fabric-network/network.sh status)" ||
  fail "the channel's LifecycleEndorsement is not every peer org: $(bash fabric-network/network.sh status | grep approval)"
version=$(bash fabric-network/network.sh status | sed -n 's/^  chaincode probe: version \(.*\), sequence 1$/\1/p')
package=$(sed -n 's/^export CORE_CHAINCODE_ID_NAME="\(.*\)"$/\1/p' "${STATE[probe.fleet]}/run.sh")
fleet_only=(-C skillchain -n probe --version "$version" --sequence 2 --signature-policy "OR('FleetMSP.peer')")
out=$( . fabric-network/env.sh fleet admin >/dev/null 2>&1
  # shellcheck disable=SC2086  # the orderer and peer arguments are several words each
  peer lifecycle chaincode approveformyorg $SKILLCHAIN_ORDERER_ARGS "${fleet_only[@]}" --package-id "$package" 2>&1 &&
  peer lifecycle chaincode commit $SKILLCHAIN_ORDERER_ARGS $SKILLCHAIN_PEER_ARGS "${fleet_only[@]}" 2>&1 ) &&
  fail "a definition only the fleet approved was committed: $out"
grep -q 'chaincode definition not agreed to by this org (UsersMSP)' <<<"$out" || fail "the refusal does not say the users did not approve: $out"
grep -q '^  chaincode probe: version .*, sequence 1$' <<<"$(bash fabric-network/network.sh status)" || fail "probe's definition changed"
grep '^Error' <<<"$out" | head -n 1

step "a changed chaincode server redeploys at the next sequence while the network runs"
sequence=$(bash fabric-network/network.sh status | sed -n 's/^  chaincode oracle: version .*, sequence \([0-9]*\)$/\1/p')
[ -n "$sequence" ] || fail "network.sh status names no committed oracle definition"
servers=$(mktemp -d)
# The binaries the fleet's servers run (their launchers' exec lines).
for cc in oracle planner probe; do
  cp "$(sed -n 's/^exec .*"\([^"]*\)"$/\1/p' "${STATE[$cc.fleet]}/run.sh")" "$servers/$cc-chaincode"
done
printf 'x' >>"$servers/oracle-chaincode"  # another build of the same server
out=$(SKILLCHAIN_CHAINCODE_DIR=$servers bash fabric-network/network.sh deploy) || fail "deploy failed: $out"
rm -rf "$servers"
echo "$out" | grep '^  oracle\|^  planner\|^  probe'
grep -q "^  oracle: committed version .* at sequence $((sequence + 1)) " <<<"$out" || fail "oracle was not redeployed at sequence $((sequence + 1)): $out"
for cc in planner probe; do
  grep -q "^  $cc: unchanged" <<<"$out" || fail "$cc was redeployed though it did not change: $out"
done
out=$(invoke_intent users user2 "Measure the plate") || fail "SubmitIntent after the redeploy failed: $out"
echo "SubmitIntent after the redeploy: committed"
# Back to the servers as built, so that COMMAND's redeploys (org add) change the policy only.
out=$(bash fabric-network/network.sh deploy) || fail "the redeploy of the built servers failed: $out"
grep -q "^  oracle: committed version .* at sequence $((sequence + 2)) " <<<"$out" || fail "oracle was not deployed back at sequence $((sequence + 2)): $out"
if [ $# -gt 0 ]; then
  step "$*"
  SKILLCHAIN_NETWORK_DIR=$NET "$@"
fi

step "still no secret readable by another user, after the redeploy and the tests' enrollments"
check_private

step "network.sh down"
pids=$(cat "$NET"/pids/*.pid)
bash fabric-network/network.sh down
trap - EXIT
left=""
for pid in $pids; do
  if alive "$pid"; then left+=" $pid"; fi
done
[ -z "$left" ] || fail "still running after down:$left"
[ ! -e "$NET" ] || fail "down left $NET behind"
echo "no process of the network is left ($(wc -w <<<"$pids") stopped)"
left=$(hosts_left)
[ -z "$left" ] || fail "down left of the hosts: $left"
[ "$hosts" = 0 ] || echo "no namespace, veth, bridge or hosts file of the hosts is left"
