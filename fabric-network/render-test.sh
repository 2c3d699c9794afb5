#!/usr/bin/env bash
# `network.sh render NODE` on a topology of its own, no network and no Fabric binaries: a peer's
# launcher with its listen address from the topology, a CA's first start with the registrar's
# secret in the environment (redacted), not on the command line, a secret of the chaincode
# servers' environment redacted, nothing written to the state folder, on hosts the node by its
# host's name in its host's namespace, and an unknown node refused naming the nodes there are.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAILED: $*" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The shipped topology with peer0.fleet moved to another address and port.
sed 's/^peer \( *\)peer0.fleet \( *\)fleet \( *\)127.0.0.1  7051 /peer \1peer0.fleet \2fleet \3127.0.0.9  27051/' \
  "$here/topology.conf" >"$work/topology.conf"
grep -q '127.0.0.9  27051' "$work/topology.conf" || fail "the fixture topology did not move peer0.fleet"
render() {
  SKILLCHAIN_TOPOLOGY=$work/topology.conf SKILLCHAIN_NETWORK_DIR=$work/net \
    SKILLCHAIN_FABRIC_HOME=$work/no-fabric bash "$here/network.sh" render "$@"
}

out=$(render peer0.fleet) || fail "render peer0.fleet failed"
grep -qx 'export CORE_PEER_LISTENADDRESS=127.0.0.9:27051' <<<"$out" || fail "no listen address from the topology in: $out"
grep -qx 'export CORE_PEER_LOCALMSPID=FleetMSP' <<<"$out" || fail "no MSP id in: $out"
grep -qx "exec \"$work/no-fabric/bin/peer\" node start" <<<"$out" || fail "no peer command line in: $out"
[ ! -e "$work/net" ] || fail "render wrote to the state folder: $(find "$work/net")"

out=$(render ca.fleet) || fail "render ca.fleet failed"
# The registrar's secret goes in the environment (argv is readable by every local user): never
# -b on the init command line, and redacted where render shows it.
init=$(grep '^# before its first start: ' <<<"$out") || fail "no init command for the CA's first start in: $out"
grep -q '^# before its first start: FABRIC_CA_SERVER_BOOT=registrar:<redacted> .*fabric-ca-server init ' <<<"$init" ||
  fail "the registrar is not passed as FABRIC_CA_SERVER_BOOT, redacted, in: $init"
! grep -qE -- ' (-b|--boot)( |=|$)' <<<"$init" || fail "the registrar is on the init command line: $init"
grep -q 'fabric-ca-server" start .*--address 127.0.0.1 --port 8054' <<<"$(tr -d '\\\n' <<<"$out")" || fail "no CA command line in: $out"
[ ! -e "$work/net" ] || fail "render of a CA made a secret: $(find "$work/net")"

mkdir -p "$work/net"
printf 'SKILLCHAIN_REQUEST_TIMEOUT_SECONDS=600\nSKILLCHAIN_API_TOKEN=hunter2\n' >"$work/net/chaincode.env"
out=$(render oracle.users) || fail "render oracle.users failed"
grep -qx 'export SKILLCHAIN_REQUEST_TIMEOUT_SECONDS=600' <<<"$out" || fail "no chaincode environment in: $out"
# The users' own server: on their address, its TLS from their CA, only their peers as clients.
grep -qx 'export CHAINCODE_SERVER_ADDRESS=127.0.0.1:9060' <<<"$out" || fail "oracle.users not on the users' address in: $out"
grep -qx "export CHAINCODE_CLIENT_CERTS=\"$work/net/crypto/users/chaincode/peers.pem\"" <<<"$out" || fail "oracle.users does not take only the users' peers in: $out"
grep -qx "export CHAINCODE_CLIENT_CA_CERT=\"$work/net/crypto/users/ca.pem\"" <<<"$out" || fail "oracle.users does not take the users' CA in: $out"
! grep -q crypto/fleet <<<"$out" || fail "the users' server reads the fleet's material: $out"
grep -qx 'export SKILLCHAIN_API_TOKEN=<redacted>' <<<"$out" || fail "a token is not redacted in: $out"
! grep -q hunter2 <<<"$out" || fail "a secret is printed: $out"

# On hosts (a state folder with a hosts file): the node binds its host's name and runs inside
# its host's network namespace.
printf '10.77.0.12 fleet.skillchain.test\n' >"$work/net/hosts"
out=$(render peer0.fleet) || fail "render peer0.fleet on hosts failed"
grep -qx 'export CORE_PEER_LISTENADDRESS=fleet.skillchain.test:27051' <<<"$out" || fail "no listen address by host name in: $out"
grep -qx "exec ip netns exec fleet.skillchain.test \"$work/no-fabric/bin/peer\" node start" <<<"$out" || fail "not run on its host in: $out"
rm "$work/net/hosts"

if err=$(render nowhere 2>&1); then fail "an unknown node was rendered: $err"; fi
grep -q "unknown node 'nowhere': one of .*peer0.fleet" <<<"$err" || fail "unclear refusal of an unknown node: $err"
if err=$(render 2>&1); then fail "render without a node succeeded: $err"; fi
grep -q "unknown node ''" <<<"$err" || fail "unclear refusal without a node: $err"
echo "render-test: ok"
