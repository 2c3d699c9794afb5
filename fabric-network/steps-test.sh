#!/usr/bin/env bash
# The per-org, per-host steps one at a time (docs/deploy.md), as each org's admin would take them,
# on a network of their own on loopback (Raft, one orderer; the topology's ports, so no other
# network may run): every step taken out of order is refused saying which step comes first, and
# nothing it refused is left half done; taken in order, `org init` of each founding org, `host up`
# of each host, `channel create` and `channel join` of both peer orgs make a channel that both
# peers hold; each step taken twice is refused; `host down` stops its host's nodes and only them;
# `down` leaves no process. No chaincode: `up` deploys those, and the live suites test them.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAILED: $*" >&2; exit 1; }
work=$(mktemp -d)
export SKILLCHAIN_NETWORK_DIR=$work/net
net() { bash "$here/network.sh" "$@"; }
trap 'net down >/dev/null 2>&1 || true; rm -rf "$work"' EXIT

# `refused WHAT -- STEP...`: the step exits non-zero and says WHAT (a fixed string).
refused() {
  local want=$1 out; shift 2
  if out=$(net "$@" 2>&1); then fail "network.sh $* was taken, not refused: $out"; fi
  grep -qF -- "$want" <<<"$out" || fail "network.sh $* was refused without saying '$want': $out"
}
# `taken STEP...`: the step succeeds.
taken() {
  local out
  out=$(net "$@" 2>&1) || fail "network.sh $* failed: $out"
}

# Out of order from nothing: each names the step that comes first.
refused "no hand-over of orderer" -- channel create
refused "not created yet (network.sh channel create)" -- channel join fleet
refused "network.sh org add fleet2" -- org init fleet2
refused "the orderer org's choice" -- org init users --bft
refused "unknown org 'nobody'" -- org init nobody
refused "SmartBFT needs 3f+1 orderers" -- org init orderer --bft --orderers 3
refused "no host 'nowhere.test'" -- host up nowhere.test
refused "is not initialised (network.sh org init fleet first)" -- host up fleet.skillchain.test
if [ -e "$work/net" ] && find "$work/net" -mindepth 1 -not -type d | grep -q .; then
  fail "the refused steps left files behind: $(find "$work/net" -mindepth 1 -not -type d)"
fi

for org in orderer fleet users oracle; do taken org init "$org"; done
refused "was initialised already" -- org init fleet
for org in orderer fleet users oracle; do
  [ -n "$(ls "$work/net/exchange/$org")" ] || fail "org init $org handed over nothing in exchange/$org"
  if find "$work/net/exchange/$org" -name '*_sk' -o -name '*.key' | grep -q .; then
    fail "exchange/$org holds a private key: $(find "$work/net/exchange/$org" -name '*_sk' -o -name '*.key')"
  fi
done
refused "does not run (network.sh host up orderer.skillchain.test)" -- channel create

for h in orderer.skillchain.test fleet.skillchain.test users.skillchain.test; do taken host up "$h"; done
refused "everything on oracle.skillchain.test runs already" -- host up oracle.skillchain.test
taken channel create
refused "exists already" -- channel create
refused "'oracle' runs no peer" -- channel join oracle
for org in fleet users; do taken channel join "$org"; done
refused "on skillchain already" -- channel join users

status=$(net status 2>&1) || fail "status failed: $status"
line=$(grep "^channel skillchain: height 1 blocks; application orgs: " <<<"$status") ||
  fail "the channel is not at height 1 on the fleet's peer: $status"
for msp in FleetMSP UsersMSP OracleMSP; do
  grep -qw "$msp" <<<"$line" || fail "$msp is not an application org of the channel: $line"
done

taken host down users.skillchain.test
status=$(net status 2>&1)
grep -qE '^  peer0.users +peer +stopped' <<<"$status" || fail "host down users left peer0.users running: $status"
grep -qE '^  peer0.fleet +peer +running' <<<"$status" || fail "host down users stopped peer0.fleet: $status"
refused "nothing on users.skillchain.test runs" -- host down users.skillchain.test
taken host up users.skillchain.test

pids=$(cat "$work"/net/pids/* 2>/dev/null | tr '\n' ' ')
taken down
for pid in $pids; do
  if kill -0 "$pid" 2>/dev/null && [ "$(ps -o stat= -p "$pid" | cut -c1)" != Z ]; then
    fail "pid $pid still runs after down"
  fi
done
[ ! -e "$work/net" ] || fail "down left $work/net"
echo "steps-test: every step refused out of order and when repeated; in order a channel both peers hold; host down stops its host's nodes only; down leaves nothing"
