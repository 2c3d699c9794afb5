#!/usr/bin/env bash
# exposed_secrets (tests/live/secrets.sh) on fixture folders, no network: the layout network.sh
# used to leave (Fabric CA's config with the registrar password 0644 in a 0755 folder, keys in
# open folders) is reported file by file; the same layout private is not; certificates are not
# secrets.
set -euo pipefail
. "$(dirname "$0")/secrets.sh"
fail() { echo "FAILED: $*" >&2; exit 1; }
fixture=$(mktemp -d)
trap 'rm -rf "$fixture"' EXIT

make_layout() {
  local net=$1
  mkdir -p "$net/ca.fleet/msp/keystore" "$net/crypto/fleet/users/user1/msp/keystore" \
    "$net/crypto/fleet/nodes/peer0/tls" "$net/crypto/fleet/users/user1/msp/signcerts" "$net/secrets"
  echo 'registry: {identities: [{name: registrar, pass: hunter2}]}' >"$net/ca.fleet/fabric-ca-server-config.yaml"
  echo key >"$net/ca.fleet/msp/keystore/IssuerSecretKey"
  echo key >"$net/crypto/fleet/users/user1/msp/keystore/priv_sk"
  echo key >"$net/crypto/fleet/nodes/peer0/tls/server.key"
  echo cert >"$net/crypto/fleet/users/user1/msp/signcerts/cert.pem"
  echo '{"keyPath": "msp/keystore/priv_sk"}' >"$net/crypto/fleet/users/user1/connection.json"
  echo pw >"$net/secrets/fleet.user1"
}

# As the scripts wrote it before: umask 022.
open=$fixture/open
(umask 022; make_layout "$open")
if listed=$(exposed_secrets "$open"); then fail "nothing reported in an open layout"; fi
echo "$listed"
for secret in ca.fleet/fabric-ca-server-config.yaml ca.fleet/msp/keystore/IssuerSecretKey \
  crypto/fleet/users/user1/msp/keystore/priv_sk crypto/fleet/nodes/peer0/tls/server.key secrets/fleet.user1; do
  grep -q "^$open/$secret (" <<<"$listed" || fail "$secret not reported: $listed"
done
grep -q 'cert.pem\|connection.json' <<<"$listed" && fail "a certificate or connection file reported: $listed"

# A private file in an open folder is still exposed (others can list and, if its mode slips,
# read it): the folder is reported.
chmod 600 "$open/ca.fleet/fabric-ca-server-config.yaml"
listed=$(exposed_secrets "$open") || true
grep -q "fabric-ca-server-config.yaml (in $open/ca.fleet, mode 755" <<<"$listed" || fail "open folder not reported: $listed"

# As network.sh writes it now: umask 077.
private=$fixture/private
(umask 077; make_layout "$private")
listed=$(exposed_secrets "$private") || fail "a private layout reported: $listed"
echo "exposed_secrets: an open layout reported file by file, a private one clean"
