# The oracle and planner chaincodes as a service: Rust servers from chaincode/, packaged as
# `ccaas`, installed on every peer, approved by the admin of every org with a peer, committed, and
# started with their package ids: one server of each chaincode per peer org, on the org's own
# host, and each peer dials only its own org's (topology.conf's CHAINCODE.ORG lines). The package
# is the same for every org (one package id, one definition all approve); each peer fills in
# where its org's server listens and which CA vouches for it (crypto.sh, write_builder_config).
# So no org's endorsement is computed by another org's process: a rogue server's results differ
# from the other orgs' and the Gateway collects no matching endorsements.
#
# Endorsement policy: AND('FleetMSP.peer','UsersMSP.peer'). Every transaction is executed by both
# orgs' peers, so neither org alone can write the ledger, and OracleSC's re-verification of a
# report runs on both sides. The price: a write needs both peers up. Once fleet2 joined (network.sh
# org add fleet2), either robot vendor's peer with the users':
# AND(OR('FleetMSP.peer','Fleet2MSP.peer'),'UsersMSP.peer').
endorsement_policy() {
  if org_joined fleet2; then
    echo "AND(OR('FleetMSP.peer','Fleet2MSP.peer'),'UsersMSP.peer')"
  else
    echo "AND('FleetMSP.peer','UsersMSP.peer')"
  fi
}

# The chaincodes the system needs, which up deploys; the topology's others (probe, the
# benchmarks' baseline) only when asked (network.sh deploy probe), then kept at every redeploy.
SYSTEM_CHAINCODES=(oracle planner)
deployed_chaincodes() {
  local cc
  for cc in $(chaincodes); do
    if printf '%s\n' "${SYSTEM_CHAINCODES[@]}" | grep -qx "$cc" || [ -f "$NET/chaincode/$cc/policy" ]; then echo "$cc"; fi
  done
}

# $SKILLCHAIN_CHAINCODE_DIR: deploy the servers found there (built elsewhere) instead of building.
chaincode_bin() {
  if [ -n "${SKILLCHAIN_CHAINCODE_DIR:-}" ]; then echo "$SKILLCHAIN_CHAINCODE_DIR/$1-chaincode"; else cargo_bin "$1-chaincode"; fi
}

# The commit the clone's programs are built from (with -dirty for uncommitted changes).
source_commit() { git -C "$REPO_DIR" describe --always --dirty --abbrev=12 2>/dev/null || echo "unknown (not a git checkout)"; }

build_chaincode_servers() {
  [ -z "${SKILLCHAIN_CHAINCODE_DIR:-}" ] || { echo "  chaincode servers from $SKILLCHAIN_CHAINCODE_DIR"; return 0; }
  echo "  the chaincode servers (network.sh build: $CARGO_PROFILE profile)"
  build_programs -q || fail "the chaincode servers did not build (bash fabric-network/network.sh build shows why)"
}

# A ccaas package made reproducibly (fixed times, owners, order; gzip without a name or time),
# so the same label always gives the same package id. It names no address and no key: each peer's
# ccaas builder fills in its own org's server address, that server's CA (root_cert) and its own
# TLS client key and certificate (mutual TLS) from its CHAINCODE_AS_A_SERVICE_BUILDER_CONFIG.
make_package() {
  local cc=$1 label=$2 out=$3 dir
  dir=$(mktemp -d)
  printf '{"address":"{{.%s_address}}","dial_timeout":"10s","tls_required":true,"client_auth_required":true,"root_cert":"{{.chaincode_root_cert}}","client_key":"{{.client_key}}","client_cert":"{{.client_cert}}"}\n' \
    "$cc" >"$dir/connection.json"
  printf '{"type":"ccaas","label":"%s"}\n' "$label" >"$dir/metadata.json"
  local tar_flags=(--sort=name --mtime=@0 --owner=0 --group=0 --numeric-owner)
  tar "${tar_flags[@]}" -C "$dir" -cf - connection.json | gzip -n >"$dir/code.tar.gz"
  tar "${tar_flags[@]}" -C "$dir" -cf - metadata.json code.tar.gz | gzip -n >"$out"
  rm -rf "$dir"
}

# Starts every org's server of chaincode $1 with package id $2 and binary $3 (stopped first with
# $4 = restart: it makes way on its address for a new package id).
start_servers() {
  local cc=$1 package_id=$2 bin=$3 restart=${4:-} n
  for n in $(servers_of "$cc"); do
    [ -z "$restart" ] || stop_node "$n"
    write_launcher "$n" "$package_id" "$bin"
    start_node "$n" "${HOST[$n]}:${PORT[$n]}"
  done
}

# The committed definition of chaincode $1 as "version sequence", or nothing.
committed_definition() {
  { as_admin fleet "$FABRIC_BIN/peer" lifecycle chaincode querycommitted -C "$CHANNEL" -n "$1" 2>/dev/null || true; } |
    sed -n 's/.*Version: \([^,]*\), Sequence: \([0-9]*\).*/\1 \2/p'
}

# Deploys chaincode $1 if its server binary changed since the committed definition (the
# definition's version is the binary's hash) or the endorsement policy did (an org joined or
# left; the policy committed is kept beside the packages): next sequence, the network stays up.
deploy_chaincode() {
  local cc=$1 bin hash label pkg package_id current version sequence p org policy
  bin=$(chaincode_bin "$cc")
  [ -x "$bin" ] || fail "no chaincode server at $bin"
  for org in $(peer_orgs); do
    [ -n "${KIND[$cc.$org]:-}" ] || fail "$TOPOLOGY has no $cc.$org: every peer org runs its own server of $cc (a chaincode line $cc.$org $org ...)"
  done
  hash=$(sha256sum "$bin" | cut -c1-12)
  label=${cc}_$hash
  mkdir -p "$NET/chaincode/$cc"
  # Same label, same bytes: a running server keeps its file. Beside it the source it was built
  # from, as the org that built it says (network.sh status shows both).
  [ -e "$NET/chaincode/$cc/$label" ] || cp "$bin" "$NET/chaincode/$cc/$label"
  [ -e "$NET/chaincode/$cc/$label.source" ] || source_commit >"$NET/chaincode/$cc/$label.source"
  pkg=$NET/chaincode/$cc/$label.tar.gz
  make_package "$cc" "$label" "$pkg"
  package_id=$(as_admin fleet "$FABRIC_BIN/peer" lifecycle chaincode calculatepackageid "$pkg")
  current=$(committed_definition "$cc")
  version=${current% *}; sequence=${current#* }
  policy=$(endorsement_policy)
  if [ "$version" = "$hash" ] && [ "$(cat "$NET/chaincode/$cc/policy" 2>/dev/null)" = "$policy" ]; then
    start_servers "$cc" "$package_id" "$NET/chaincode/$cc/$label"
    echo "  $cc: unchanged (version $hash, sequence $sequence)"
    return
  fi
  sequence=$(( ${sequence:-0} + 1 ))
  for p in $(nodes_of peer); do
    org=${NODE_ORG[$p]}
    # A here-string, not `| grep -q`: grep quits at the first match, and under pipefail the
    # CLI's SIGPIPE would make an installed package look missing.
    if ! grep -q "Package ID: $package_id," <<<"$(as_admin "$org" "$FABRIC_BIN/peer" lifecycle chaincode queryinstalled 2>/dev/null)"; then
      as_admin "$org" "$FABRIC_BIN/peer" lifecycle chaincode install "$pkg" >>"$(log_file "$p-cli")" 2>&1 ||
        { tail -n 5 "$(log_file "$p-cli")" >&2; fail "$cc could not be installed on $p"; }
    fi
  done
  start_servers "$cc" "$package_id" "$NET/chaincode/$cc/$label" restart
  local definition=(-C "$CHANNEL" -n "$cc" --version "$hash" --sequence "$sequence" --signature-policy "$policy")
  for org in $(peer_orgs); do
    # shellcheck disable=SC2086  # the orderer arguments are several words
    as_admin "$org" sh -c '"$0" lifecycle chaincode approveformyorg $SKILLCHAIN_ORDERER_ARGS "$@"' \
      "$FABRIC_BIN/peer" "${definition[@]}" --package-id "$package_id" >>"$(log_file "$cc-deploy")" 2>&1 ||
      { tail -n 5 "$(log_file "$cc-deploy")" >&2; fail "$org could not approve $cc sequence $sequence"; }
  done
  as_admin fleet sh -c '"$0" lifecycle chaincode commit $SKILLCHAIN_ORDERER_ARGS $SKILLCHAIN_PEER_ARGS "$@"' \
    "$FABRIC_BIN/peer" "${definition[@]}" >>"$(log_file "$cc-deploy")" 2>&1 ||
    { tail -n 5 "$(log_file "$cc-deploy")" >&2; fail "$cc sequence $sequence could not be committed"; }
  echo "$policy" >"$NET/chaincode/$cc/policy"
  echo "  $cc: committed version $hash at sequence $sequence (package $package_id)"
}

# Deploys the chaincodes named (default: those deployed_chaincodes lists) where they changed.
deploy_chaincodes() {
  local cc
  for cc in "$@"; do chaincodes | grep -qx "$cc" || fail "deploy: no chaincode '$cc' in $TOPOLOGY (there: $(chaincodes | tr '\n' ' '))"; done
  build_chaincode_servers
  # shellcheck disable=SC2046  # one chaincode a word
  [ $# -gt 0 ] || set -- $(deployed_chaincodes)
  for cc in "$@"; do deploy_chaincode "$cc"; done
}
