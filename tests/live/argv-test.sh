#!/usr/bin/env bash
# No secret on a command line (issue #37), without a network: the founding orgs' crypto
# (fabric-network/lib/crypto.sh: each CA's init, every register and enroll) run against fake
# fabric-ca-server and fabric-ca-client binaries that record their argv as the kernel shows it
# (/proc/PID/cmdline, readable by every local user) and the secrets they were given; no record's
# argv holds a secret of the network (argv_secrets_in, tests/live/argv-check.sh), yet every
# secret arrived, in the environment: the registrar's at init, each identity's at register and
# enroll. A secret passed as an argument is reported, by its name only. Then check_argv on live
# fixture processes: a network's process (a child of one named by a pid file) holding a secret
# is reported, without it the check passes, and with no secret or no process it refuses to pass.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
started=()
cleanup() {
  local pid
  for pid in "${started[@]}"; do kill "$pid" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
umask 077
export SKILLCHAIN_NETWORK_DIR=$work/net SKILLCHAIN_FABRIC_HOME=$work/fabric
export ARGV_TEST_CALLS=$work/calls
mkdir -p "$SKILLCHAIN_FABRIC_HOME/bin" "$ARGV_TEST_CALLS"
. "$here/../../fabric-network/lib/common.sh"
. "$FN_DIR/lib/nodes.sh"
. "$FN_DIR/lib/hosts.sh"
. "$FN_DIR/lib/crypto.sh"
. "$here/argv-check.sh"
fail() { echo "FAILED: $*" >&2; exit 1; }
load_topology
# A CA's start is its launcher (run.sh, checked below) and listening takes a real CA
# (fabric-network/steps-test.sh starts real ones).
start_node() { :; }

# What each fake records: its argv as /proc shows it (LABEL<TAB>argv, argv_secrets_in's input),
# and what it was given as "what org-or-ca name secret" (flags first, then the environment, as
# Fabric CA 1.5 takes them).
cat >"$FABRIC_BIN/fabric-ca-client" <<'FAKE'
#!/usr/bin/env bash
set -euo pipefail
rec=$(mktemp "$ARGV_TEST_CALLS/client.XXXXXX")
printf '%s\t%s\n' "fabric-ca-client $1 (pid $$)" "$(tr '\0' ' ' </proc/$$/cmdline)" >"$rec.argv"
what=$1 url=${FABRIC_CA_CLIENT_URL:-} name="" secret=${FABRIC_CA_CLIENT_ID_SECRET:-} msp=$FABRIC_CA_CLIENT_HOME/msp
shift
while [ $# -gt 0 ]; do
  case "$1" in
    -u|--url) url=$2; shift ;;
    --id.name) name=$2; shift ;;
    --id.secret) secret=$2; shift ;;
    --mspdir|-M) msp=$2; shift ;;
  esac
  shift
done
org=$(basename "$(dirname "$FABRIC_CA_CLIENT_HOME")")
case "$what" in
  enroll)
    [[ $url =~ ^https://([^:@/]+):([^@/]+)@ ]] ||
      { echo "Error: The URL of the fabric CA server is missing the enrollment ID and secret" >&2; exit 1; }
    name=${BASH_REMATCH[1]} secret=${BASH_REMATCH[2]}
    mkdir -p "$msp/cacerts" "$msp/keystore" "$msp/signcerts"
    echo cert >"$msp/cacerts/localhost-7054.pem"; echo key >"$msp/keystore/0a1b_sk"; echo cert >"$msp/signcerts/cert.pem" ;;
  register)
    [ -f "$FABRIC_CA_CLIENT_HOME/msp/signcerts/cert.pem" ] || { echo "Error: the registrar is not enrolled" >&2; exit 1; } ;;
esac
echo "client-$what $org $name $secret" >"$rec.got"
FAKE
cat >"$FABRIC_BIN/fabric-ca-server" <<'FAKE'
#!/usr/bin/env bash
set -euo pipefail
rec=$(mktemp "$ARGV_TEST_CALLS/server.XXXXXX")
printf '%s\t%s\n' "fabric-ca-server $1 (pid $$)" "$(tr '\0' ' ' </proc/$$/cmdline)" >"$rec.argv"
boot=${FABRIC_CA_SERVER_BOOT:-} home=""
while [ $# -gt 0 ]; do
  case "$1" in -b|--boot) boot=$2; shift ;; -H|--home) home=$2; shift ;; esac
  shift
done
[ -n "$boot" ] || { echo "Error: The '-b user:pass' option is required" >&2; exit 1; }
echo "server-init $(basename "$home") ${boot%%:*} ${boot#*:}" >"$rec.got"
# A CA key and certificate, which issue_ca_tls signs the CA's TLS certificate with.
mkdir -p "$home/msp/keystore"
openssl ecparam -name prime256v1 -genkey -noout | openssl pkcs8 -topk8 -nocrypt -out "$home/msp/keystore/ca_sk"
openssl req -x509 -new -key "$home/msp/keystore/ca_sk" -subj "/CN=$(basename "$home")" -days 1 -out "$home/ca-cert.pem" 2>/dev/null
FAKE
chmod 700 "$FABRIC_BIN"/*

mkdir -p "$NET/logs" "$NET/pids"
for org in "${FOUNDERS[@]}"; do
  org_crypto "$org"
  for n in $(org_nodes_of chaincode "$org"); do enroll_chaincode_server "$n"; done
done

# Every call made, each given the secret the network keeps for it.
for kind in server-init client-register client-enroll; do
  grep -q "^$kind " "$ARGV_TEST_CALLS"/*.got || fail "no $kind call recorded: the crypto did not run its CA binaries"
done
while read -r kind who name secret; do
  case "$kind:$name" in
    server-init:registrar) id=$who.registrar ;;
    client-enroll:registrar) id=$(ca_of "$who").registrar ;;
    client-*) id=$who.$name ;;
    *) fail "unexpected call: $kind $who $name" ;;
  esac
  [ -f "$NET/secrets/$id" ] || fail "$kind of $name ($who) without a secret of the network's ($NET/secrets/$id)"
  [ "$secret" = "$(<"$NET/secrets/$id")" ] || fail "$kind of $name ($who) was not given secrets/$id (in the environment or at all)"
done < <(cat "$ARGV_TEST_CALLS"/*.got)
calls=$(cat "$ARGV_TEST_CALLS"/*.got | wc -l)
secrets=$(find "$NET/secrets" -type f | wc -l)

# No argv holds a secret, nor does any launcher (run.sh, which the node's process runs).
listed=$(cat "$ARGV_TEST_CALLS"/*.argv | argv_secrets_in "$NET") || fail "secrets on the command line:
$listed"
for ca in $(nodes_of ca); do
  listed=$(sed "s|^|${STATE[$ca]}/run.sh\t|" "${STATE[$ca]}/run.sh" | argv_secrets_in "$NET") || fail "a secret in a launcher: $listed"
done
echo "crypto of ${FOUNDERS[*]}: $calls Fabric CA calls, each given its secret, none on its command line ($secrets secrets)"

# A secret passed as an argument, as crypto.sh did before, is reported by name only.
secret=$(<"$NET/secrets/fleet.atlas-1")
FABRIC_CA_CLIENT_HOME=$(org_dir fleet)/registrar "$FABRIC_BIN/fabric-ca-client" register --id.name atlas-1 --id.secret "$secret"
if listed=$(cat "$ARGV_TEST_CALLS"/*.argv | argv_secrets_in "$NET"); then fail "--id.secret on the command line not reported"; fi
grep -q "fabric-ca-client register (pid [0-9]*): .*--id.secret <secret secrets/fleet.atlas-1>" <<<"$listed" || fail "not reported by name: $listed"
! grep -qF "$secret" <<<"$listed" || fail "the report shows the secret itself: $listed"
# So is a token of the chaincode servers' environment.
printf 'SKILLCHAIN_REQUEST_TIMEOUT_SECONDS=600\nSKILLCHAIN_API_TOKEN=hunter2hunter2\n' >"$NET/chaincode.env"
if listed=$(printf 'some-daemon\tdaemon --token hunter2hunter2 --timeout 600\n' | argv_secrets_in "$NET"); then
  fail "a chaincode.env token on the command line not reported"
fi
[ "$listed" = "some-daemon: daemon --token <secret chaincode.env:SKILLCHAIN_API_TOKEN> --timeout 600" ] || fail "token not reported by name: $listed"
rm "$NET/chaincode.env"

# check_argv on live processes. The network's: a node (its pid file) whose child holds a secret
# in its argv (handed over in the environment, so only the child shows it), blocked on a fifo.
mkfifo "$work/hold"
# shellcheck disable=SC2016  # expanded by the fixture shells
HOLD='read -r _ <"$1"' FIFO=$work/hold SECRET=$secret \
  bash -c 'bash -c "$HOLD" holder "$FIFO" "$SECRET" & echo $! >"$FIFO.child"; wait' &
node=$!; started+=("$node")
for _ in $(seq 50); do [ -s "$work/hold.child" ] && break; sleep 0.1; done
child=$(<"$work/hold.child"); started+=("$child")
echo "$node" >"$NET/pids/peer0.fleet.pid"
for _ in $(seq 50); do grep -qF "$work/hold" "/proc/$child/cmdline" 2>/dev/null && break; sleep 0.1; done
if listed=$(check_argv "$NET"); then fail "check_argv passed with a secret on a command line: $listed"; fi
grep -qx "pid $child (under peer0.fleet): bash -c read -r _ <\"\$1\" holder $work/hold <secret secrets/fleet.atlas-1>" <<<"$listed" ||
  fail "the child of peer0.fleet holding secrets/fleet.atlas-1 not reported as such: $listed"
! grep -qF "$secret" <<<"$listed" || fail "check_argv shows the secret itself: $listed"
[ "$(wc -l <<<"$listed")" = 1 ] || fail "more reported than the one process: $listed"
kill "$child"; wait "$node" 2>/dev/null || true
# Without it: the node's process alone, which holds none.
sleep 60 & node=$!; started+=("$node")
echo "$node" >"$NET/pids/peer0.fleet.pid"
listed=$(check_argv "$NET") || fail "check_argv failed with no secret on a command line: $listed"
grep -q '^the command lines of [0-9]* processes (1 of the network) hold none of its [0-9]* secrets$' <<<"$listed" ||
  fail "unexpected summary: $listed"
echo "check_argv: $listed"
# Nothing to check is not a pass.
rm "$NET/pids/peer0.fleet.pid"
if listed=$(check_argv "$NET"); then fail "check_argv passed with no process of the network: $listed"; fi
grep -q "no process of the network at $NET runs" <<<"$listed" || fail "unclear refusal without a process: $listed"
if listed=$(check_argv "$work/empty"); then fail "check_argv passed with no secret: $listed"; fi
grep -q "no secret under $work/empty/secrets/" <<<"$listed" || fail "unclear refusal without a secret: $listed"
echo "argv-test: ok"
