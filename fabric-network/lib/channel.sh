# The ordering service, the peers and the channel: configtx.yaml written from the topology and
# the orgs' exchange folders (what each handed over: never another org's own folder), the
# channel created through the channel participation API (Fabric 3 has no system channel), the
# peers joined from block 0 as their orgs' admins fetch it from the orderer.

# Node configuration: the release's sampleconfig/ with the two changes a Docker-less peer needs.
# Written once per state folder (running nodes and the peer CLI read it).
write_fabric_config() {
  local cfg=$NET/config
  [ ! -f "$cfg/core.yaml" ] || [ ! -f "$cfg/orderer.yaml" ] || return 0
  mkdir -p "$cfg"
  cp "$FABRIC_HOME/config/orderer.yaml" "$cfg/orderer.yaml"
  # externalBuilders: the chaincode-as-a-service builder built by install.sh, instead of the path
  # inside Fabric's Docker image. vm.endpoint: no Docker engine; chaincode runs as a service.
  sed -e "s#path: /opt/hyperledger/ccaas_builder#path: $FABRIC_HOME/builder#" \
      -e 's#endpoint: unix:///var/run/docker.sock#endpoint: ""#' \
      "$FABRIC_HOME/config/core.yaml" >"$cfg/core.yaml"
  grep -q "path: $FABRIC_HOME/builder" "$cfg/core.yaml" || fail "could not point core.yaml's externalBuilders at $FABRIC_HOME/builder"
}

# Org $1's entry of configtx.yaml, its MSP folder the one it handed over.
org_block() {
  local org=$1 msp=${MSP_OF[$1]} p anchors="" ords=""
  for p in $(org_nodes_of peer "$org"); do
    anchors+="
      - Host: ${HOST[$p]}
        Port: ${PORT[$p]}"
  done
  if [ "$org" = orderer ]; then
    for p in $(nodes_of orderer); do ords+="
      - ${HOST[$p]}:${PORT[$p]}"; done
  fi
  cat <<YAML
  - &$org
    Name: $msp
    ID: $msp
    MSPDir: $(exchange_dir "$org")/msp
    Policies:
      Readers: {Type: Signature, Rule: "OR('$msp.member')"}
      Writers: {Type: Signature, Rule: "OR('$msp.member')"}
      Admins: {Type: Signature, Rule: "OR('$msp.admin')"}
      Endorsement: {Type: Signature, Rule: "OR('$msp.peer')"}
YAML
  # Anchor peers in the genesis block: the Gateway finds the other org's endorser through them.
  [ -n "$anchors" ] && echo "    AnchorPeers:$anchors"
  [ -n "$ords" ] && echo "    OrdererEndpoints:$ords"
  return 0
}

write_configtx() {
  local batch_timeout=$1 mode o i=0 consenters=""
  mode=$(consensus)
  for o in $(nodes_of orderer); do
    i=$((i + 1))
    local tls; tls=$(consenter_cert "$o" tls)
    if [ "$mode" = bft ]; then
      consenters+="
      - {ID: $i, Host: ${HOST[$o]}, Port: ${PORT[$o]}, MSPID: OrdererMSP, Identity: $(consenter_cert "$o" identity), ClientTLSCert: $tls, ServerTLSCert: $tls}"
    else
      consenters+="
        - {Host: ${HOST[$o]}, Port: ${PORT[$o]}, ClientTLSCert: $tls, ServerTLSCert: $tls}"
    fi
  done
  {
    echo "Organizations:"
    for org in "${FOUNDERS[@]}"; do org_block "$org"; done
    cat <<YAML
Capabilities:
  Channel: &ChannelCapabilities {V3_0: true}
  Orderer: &OrdererCapabilities {V2_0: true}
  Application: &ApplicationCapabilities {V2_5: true}
Profiles:
  SkillChain:
    Policies:
      Readers: {Type: ImplicitMeta, Rule: "ANY Readers"}
      Writers: {Type: ImplicitMeta, Rule: "ANY Writers"}
      Admins: {Type: ImplicitMeta, Rule: "MAJORITY Admins"}
    Capabilities: *ChannelCapabilities
    Orderer:
YAML
    if [ "$mode" = bft ]; then
      cat <<YAML
      OrdererType: BFT
      ConsenterMapping:$consenters
      SmartBFT:
        # How long the leader waits to fill a batch: SmartBFT's BatchTimeout.
        RequestBatchMaxInterval: $batch_timeout
        RequestBatchMaxCount: 100
        RequestForwardTimeout: 2s
        RequestComplainTimeout: 20s
        RequestAutoRemoveTimeout: 3m0s
        ViewChangeResendInterval: 5s
        ViewChangeTimeout: 20s
        LeaderHeartbeatTimeout: 1m0s
        CollectTimeout: 1s
        RequestBatchMaxBytes: 10485760
        IncomingMessageBufferSize: 200
        RequestPoolSize: 100000
        LeaderHeartbeatCount: 10
YAML
    else
      cat <<YAML
      OrdererType: etcdraft
      EtcdRaft:
        Consenters:$consenters
        Options: {TickInterval: 500ms, ElectionTick: 10, HeartbeatTick: 1, MaxInflightBlocks: 5, SnapshotIntervalSize: 16 MB}
YAML
    fi
    cat <<YAML
      # Latency over batching: the sample's 2 s makes every transaction wait up to 2 s for its
      # block on a quiet network; under load MaxMessageCount still cuts blocks early.
      BatchTimeout: $batch_timeout
      BatchSize: {MaxMessageCount: 500, AbsoluteMaxBytes: 10 MB, PreferredMaxBytes: 2 MB}
      Organizations: [*orderer]
      Policies:
        Readers: {Type: ImplicitMeta, Rule: "ANY Readers"}
        Writers: {Type: ImplicitMeta, Rule: "ANY Writers"}
        Admins: {Type: ImplicitMeta, Rule: "MAJORITY Admins"}
        BlockValidation: {Type: ImplicitMeta, Rule: "ANY Writers"}
      Capabilities: *OrdererCapabilities
    Application:
      # The oracle org has no peer; its members are clients only.
      Organizations: [*fleet, *users, *oracle]
      Policies:
        Readers: {Type: ImplicitMeta, Rule: "ANY Readers"}
        Writers: {Type: ImplicitMeta, Rule: "ANY Writers"}
        Admins: {Type: ImplicitMeta, Rule: "MAJORITY Admins"}
        # Every org with a peer approves a chaincode definition (lifecycle_rule).
        LifecycleEndorsement: {Type: Signature, Rule: "$(lifecycle_rule $(peer_msps))"}
        Endorsement: {Type: ImplicitMeta, Rule: "MAJORITY Endorsement"}
      Capabilities: *ApplicationCapabilities
YAML
  } >"$NET/config/configtx.yaml"
}

osnadmin_join() {
  local o=$1 a; a=$(user_dir orderer admin)
  local out
  out=$("$FABRIC_BIN/osnadmin" channel join --channelID "$CHANNEL" --config-block "$(genesis_block)" \
    -o "${HOST[$o]}:${ADMIN[$o]}" --ca-file "$(org_ca_cert orderer)" \
    --client-cert "$a/tls/server.crt" --client-key "$a/tls/server.key" 2>&1) ||
    { echo "$out" >&2; node_failed "$o" "refused to join channel $CHANNEL"; }
  # A here-string, not `echo | grep -q`: grep quits at the first match, and under pipefail the
  # echo's SIGPIPE would fail a join that succeeded.
  grep -q '"status": *"active"\|Status: 201' <<<"$out" || { echo "$out" >&2; node_failed "$o" "did not join channel $CHANNEL"; }
}

# Peer CLI as an org's admin against its peer: the environment env.sh gives.
as_admin() {
  local org=$1; shift
  ( # shellcheck source=/dev/null
    . "$FN_DIR/env.sh" "$org" admin >/dev/null 2>&1 && "$@" )
}

# The orderer org's admin: the genesis block from the exchange folders (BatchTimeout $1), and
# every orderer (running) joined to it.
channel_create() {
  local batch_timeout=$1 o
  write_fabric_config
  write_configtx "$batch_timeout"
  mkdir -p "$NET/channel"
  "$FABRIC_BIN/configtxgen" -configPath "$NET/config" -profile SkillChain -channelID "$CHANNEL" \
    -outputBlock "$(genesis_block)" >>"$(log_file configtxgen)" 2>&1 ||
    { tail -n 5 "$(log_file configtxgen)" >&2; fail "configtxgen could not write the genesis block (log: $(log_file configtxgen))"; }
  for o in $(nodes_of orderer); do osnadmin_join "$o"; done
}
genesis_block() { echo "$NET/channel/$CHANNEL.block"; }

# Org $1's admin joins its peers (running) from block 0, fetched from the orderer.
channel_join() {
  local p
  for p in $(org_nodes_of peer "$1"); do
    fetch_genesis "$1" "${STATE[$p]}/$CHANNEL-0.block"
    join_peer "$p" "${STATE[$p]}/$CHANNEL-0.block"
  done
}

# Block 0 of the channel, as org $1's admin fetches it from an orderer once its org is a
# member (an orderer may take a moment to start the channel, or to apply the config update
# that made the org a member: one a block behind, as after a cut, refuses FORBIDDEN until it
# catches up, so each try asks the next orderer).
fetch_genesis() {
  local org=$1 out=$2 i o
  local orderers=($(nodes_of orderer))
  for i in $(seq 0 59); do
    o=${orderers[i % ${#orderers[@]}]}
    # shellcheck disable=SC2016  # -o after $SKILLCHAIN_ORDERER_ARGS: the last one is the one asked
    as_admin "$org" sh -c '"$0" channel fetch 0 "$1" -c "$2" $SKILLCHAIN_ORDERER_ARGS -o "$3"' \
      "$FABRIC_BIN/peer" "$out" "$CHANNEL" "${HOST[$o]}:${PORT[$o]}" >>"$(log_file "$org-fetch")" 2>&1 && return 0
    sleep 0.5
  done
  tail -n 5 "$(log_file "$org-fetch")" >&2
  fail "${MSP_OF[$org]}'s admin could not fetch block 0 of $CHANNEL (log: $(log_file "$org-fetch"))"
}

# Peer $1 joins the channel from block $2 (the genesis block), as its org's admin.
join_peer() {
  as_admin "${NODE_ORG[$1]}" "$FABRIC_BIN/peer" channel join -b "$2" >>"$(log_file "$1-cli")" 2>&1 ||
    { tail -n 5 "$(log_file "$1-cli")" >&2; node_failed "$1" "could not join channel $CHANNEL"; }
}

# A change of the channel's configuration, as its admins make one. `config_fetch ORG DIR`: the
# current config (DIR/config.json), fetched from the orderer by ORG's admin and decoded;
# `config_update DIR SIGNERS...`: the update from DIR/config.json to DIR/modified.json
# (configtxlator compute_update), wrapped in an envelope, signed by each signer org's admin
# (the last one submits it, which signs too). The orderer checks the signatures against the
# policy of what changed (a new org in the Application group: its Admins, MAJORITY).
configtxlator() {
  "$FABRIC_BIN/configtxlator" "$@" 2>>"$(log_file configtxlator)" ||
    { tail -n 5 "$(log_file configtxlator)" >&2; fail "configtxlator $1 failed (log: $(log_file configtxlator))"; }
}

config_fetch() {
  local org=$1 dir=$2
  mkdir -p "$dir"
  # shellcheck disable=SC2016  # $SKILLCHAIN_ORDERER_ARGS: env.sh's, in the admin's shell
  as_admin "$org" sh -c '"$0" channel fetch config "$1" -c "$2" $SKILLCHAIN_ORDERER_ARGS' \
    "$FABRIC_BIN/peer" "$dir/config_block.pb" "$CHANNEL" >>"$(log_file config-update)" 2>&1 ||
    { tail -n 5 "$(log_file config-update)" >&2; fail "${MSP_OF[$org]}'s admin could not fetch the config of $CHANNEL (log: $(log_file config-update))"; }
  configtxlator proto_decode --input "$dir/config_block.pb" --type common.Block |
    jq '.data.data[0].payload.data.config' >"$dir/config.json"
}

# The MSP ids of the channel's application orgs, as config_fetch's DIR/config.json has them.
# Who must approve a chaincode definition before it can be committed (the Application group's
# LifecycleEndorsement): every org with a peer. A definition sets the endorsement policy, which is
# each peer org's check on the others; under the sample's MAJORITY the others could commit one
# that drops it (fleet and fleet2 without the users, once a third org ran a peer).
peer_msps() { local o; for o in $(peer_orgs); do echo "${MSP_OF[$o]}"; done; }
lifecycle_rule() { local m r=""; for m in "$@"; do r+="${r:+,}'$m.peer'"; done; echo "AND($r)"; }
# The same rule as the channel config holds it (a SignaturePolicyEnvelope in JSON), for a config
# update that adds or removes a peer org.
lifecycle_policy_json() {
  jq -n '$ARGS.positional as $m | {type: 1, value: {version: 0,
    identities: [$m[] | {principal: {msp_identifier: ., role: "PEER"}, principal_classification: "ROLE"}],
    rule: {n_out_of: {n: ($m | length), rules: [range($m | length) | {signed_by: .}]}}}}' --args "$@"
}
# The MSPs whose peers the channel's LifecycleEndorsement names, from the config in DIR.
lifecycle_msps() {
  jq -r '.channel_group.groups.Application.policies.LifecycleEndorsement.policy.value.identities[]?.principal.msp_identifier' "$1/config.json"
}

application_orgs() { jq -r '.channel_group.groups.Application.groups | keys[]' "$1/config.json"; }

config_update() {
  local dir=$1; shift
  local last=${!#} org
  configtxlator proto_encode --input "$dir/config.json" --type common.Config --output "$dir/config.pb"
  configtxlator proto_encode --input "$dir/modified.json" --type common.Config --output "$dir/modified.pb"
  configtxlator compute_update --channel_id "$CHANNEL" --original "$dir/config.pb" --updated "$dir/modified.pb" --output "$dir/update.pb"
  configtxlator proto_decode --input "$dir/update.pb" --type common.ConfigUpdate |
    jq --arg channel "$CHANNEL" '{payload: {header: {channel_header: {channel_id: $channel, type: 2}}, data: {config_update: .}}}' >"$dir/envelope.json"
  configtxlator proto_encode --input "$dir/envelope.json" --type common.Envelope --output "$dir/envelope.pb"
  for org in "$@"; do
    [ "$org" = "$last" ] && break
    as_admin "$org" "$FABRIC_BIN/peer" channel signconfigtx -f "$dir/envelope.pb" >>"$(log_file config-update)" 2>&1 ||
      { tail -n 5 "$(log_file config-update)" >&2; fail "${MSP_OF[$org]}'s admin could not sign the config update (log: $(log_file config-update))"; }
  done
  # shellcheck disable=SC2016
  as_admin "$last" sh -c '"$0" channel update -f "$1" -c "$2" $SKILLCHAIN_ORDERER_ARGS' \
    "$FABRIC_BIN/peer" "$dir/envelope.pb" "$CHANNEL" >>"$(log_file config-update)" 2>&1 ||
    { tail -n 5 "$(log_file config-update)" >&2; fail "the orderer refused the config update signed by the admins of $(for org in "$@"; do printf '%s ' "${MSP_OF[$org]}"; done)(log: $(log_file config-update))"; }
}

# The peers' view of each other through discovery (what the Gateway uses to find endorsers):
# gossip needs a few seconds after the join, and after an install, before a peer knows the other
# org's peer and its chaincodes. Waits until every peer sees every peer with chaincodes $*.
wait_for_discovery() {
  local p q org admin seen i ok
  for p in $(nodes_of peer); do
    org=${NODE_ORG[$p]}; admin=$(user_dir "$org" admin)/msp
    for i in $(seq 1 120); do
      seen=$(FABRIC_LOGGING_SPEC=error "$FABRIC_BIN/discover" peers --channel "$CHANNEL" \
        --server "${HOST[$p]}:${PORT[$p]}" --peerTLSCA "$(org_ca_cert "$org")" \
        --userKey "$admin/keystore/priv_sk" --userCert "$admin/signcerts/cert.pem" --MSP "${MSP_OF[$org]}" 2>/dev/null | tr -d ' \t\n') || seen=""
      ok=1
      for q in $(nodes_of peer); do
        grep -q "\"Endpoint\":\"${HOST[$q]}:${PORT[$q]}\"" <<<"$seen" || ok=0
      done
      for cc in "$@"; do
        # Each peer lists the chaincodes installed on it.
        [ "$(grep -o "\"$cc\"" <<<"$seen" | wc -l)" -ge "$(nodes_of peer | wc -l)" ] || ok=0
      done
      [ "$ok" = 1 ] && break
      sleep 0.5
    done
    [ "$ok" = 1 ] || node_failed "$p" "does not see every peer${*:+ with chaincodes $*} through discovery after 60 s (it sees: $(grep -o '"Endpoint":"[^"]*"\|"Chaincodes":\[[^]]*\]' <<<"$seen" | tr '\n' ' '))"
  done
}

# The orderer leading consensus on the channel, with its host ("NODE HOST"), as the orderers say
# on their operations listeners (the is_leader metric, over mutual TLS as the orderer org's admin);
# nothing while none answers that it leads (an election, a view change, the leader cut off).
consensus_leader() {
  local o metric tls; tls=$(user_dir orderer admin)/tls
  case "$(consensus)" in bft) metric=consensus_BFT_is_leader ;; *) metric=consensus_etcdraft_is_leader ;; esac
  for o in $(nodes_of orderer); do
    curl -sS --max-time 3 --cacert "$(org_ca_cert orderer)" --cert "$tls/server.crt" --key "$tls/server.key" \
      "https://${HOST[$o]}:${OPS[$o]}/metrics" 2>/dev/null | grep -qx "$metric{channel=\"$CHANNEL\"} 1" &&
      { echo "$o ${HOST[$o]}"; return 0; }
  done
  return 0
}
