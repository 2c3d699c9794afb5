# Sets the peer CLI's environment for one identity of the SkillChain network, as test-network's
# setOrgEnv does:
#   . fabric-network/env.sh users user1      (org: fleet | users | oracle | orderer)
# then, for example:
#   peer chaincode query -C skillchain -n planner -c '{"function":"GetCatalog","Args":[]}'
#   peer chaincode invoke $SKILLCHAIN_ORDERER_ARGS $SKILLCHAIN_PEER_ARGS --waitForEvent \
#     -C skillchain -n oracle -c '{"function":"SubmitIntent","Args":["Weld these two plates"]}'
# $SKILLCHAIN_PEER_ARGS names every peer: the endorsement policy wants both orgs' peers.
# $SKILLCHAIN_CONNECTION is the identity's connection file for the Rust programs (--connection).
# Sourcing it changes nothing but exported variables; a bad argument changes nothing at all.
__skillchain_env=$(
  set -eu
  org=${1:-}; who=${2:-}
  . "$(dirname "${BASH_SOURCE[0]}")/lib/common.sh"
  [ -n "$org" ] && [ -n "$who" ] || fail "usage: . fabric-network/env.sh <fleet|users|oracle|orderer> <identity>   (e.g. users user1, fleet admin, fleet atlas-1, oracle oracle1)"
  [ -n "${MSP_OF[$org]:-}" ] || fail "unknown org '$org': fleet, users, oracle or orderer"
  load_topology
  dir=$(user_dir "$org" "$who")
  [ -d "$dir/msp" ] || fail "no identity '$who' in org $org under $NET (is the network up? identities: $(ls "$(org_dir "$org")/users" 2>/dev/null | tr '\n' ' '))"
  peer=$(gateway_peer_of "$org")
  peers=""
  for p in $(nodes_of peer); do
    peers+=" --peerAddresses ${HOST[$p]}:${PORT[$p]} --tlsRootCertFiles $(ca_cert_seen_by "$org" "${NODE_ORG[$p]}")"
  done
  cat <<VARS
export PATH="$FABRIC_BIN:\${PATH//$FABRIC_BIN:/}"
export FABRIC_CFG_PATH="$NET/config"
export FABRIC_LOGGING_SPEC=info:grpc=error
export CORE_PEER_LOCALMSPID=${MSP_OF[$org]}
export CORE_PEER_MSPCONFIGPATH="$dir/msp"
export CORE_PEER_ADDRESS=${HOST[$peer]}:${PORT[$peer]}
export CORE_PEER_TLS_ENABLED=true
export CORE_PEER_TLS_ROOTCERT_FILE="$(ca_cert_seen_by "$org" "${NODE_ORG[$peer]}")"
export ORDERER_CA="$(ca_cert_seen_by "$org" orderer)"
export SKILLCHAIN_ORDERER_ARGS="-o $(orderer_endpoint) --tls --cafile $(ca_cert_seen_by "$org" orderer)"
export SKILLCHAIN_PEER_ARGS="${peers# }"
export SKILLCHAIN_CONNECTION="$dir/connection.json"
VARS
  echo "echo 'peer CLI: $who of ${MSP_OF[$org]} at $peer (${HOST[$peer]}:${PORT[$peer]}); connection file: \$SKILLCHAIN_CONNECTION' >&2"
) && eval "$__skillchain_env"
unset __skillchain_env
