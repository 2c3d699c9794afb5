# Identities from Fabric CA: one CA per org (TLS on), which issues both its org's enrollment
# certificates (with the skillchain.* attributes) and the TLS certificates of its nodes.
# Layout under $NET/crypto/<org>/:
#   ca.pem                  the org's CA certificate (also the root of its TLS certificates)
#   msp/                    the org's MSP as the channel configuration holds it
#   registrar/              the CA's bootstrap identity, which registers everyone else
#   nodes/<node>/{msp,tls}  a peer's or orderer's signing identity and TLS server certificate
#   users/<name>/{msp,tls,connection.json}  a client identity, its TLS client certificate, and
#                           the connection file the Rust programs read
#   chaincode/<name>/tls/   (each peer org) its chaincode server's TLS certificate; peers.pem
#                           beside it: the only clients its servers accept, its own peers
# and what the org hands to the others (no key) under $NET/exchange/<org>/ (write_org_definition).

ca_of() {
  local n
  for n in $(nodes_of ca); do
    if [ "${NODE_ORG[$n]}" = "$1" ]; then echo "$n"; return 0; fi
  done
  fail "$TOPOLOGY has no CA for org $1"
}

# fabric-ca-client at org $1's CA, from its registrar's home. No secret in the arguments: argv
# is readable by every local user (/proc/PID/cmdline), a process's environment by its owner only
# (tests/live/argv-test.sh). Secrets come through ca_register and ca_enroll, in the environment.
ca_client() {
  local org=$1; shift
  local ca; ca=$(ca_of "$org")
  # register prints the secret it registered ("Password: …"): not into the log.
  FABRIC_CA_CLIENT_HOME=$(org_dir "$org")/registrar "$FABRIC_BIN/fabric-ca-client" "$@" \
    --tls.certfiles "$(org_ca_cert "$org")" 2>&1 | redact_secrets >>"$(log_file "$ca-client")" ||
    { tail -n 5 "$(log_file "$ca-client")" >&2; fail "fabric-ca-client $1 at $ca failed (log: $(log_file "$ca-client"))"; }
}

# Log text without the secrets Fabric CA prints: a registered identity's password, the bootstrap
# registrar's (its init logs its config, "boot: registrar:…").
redact_secrets() { sed -E -e 's/(Password: ).*/\1<redacted>/' -e 's/(registrar:)[^ "]+/\1<redacted>/g'; }

ca_url() { local ca; ca=$(ca_of "$1"); echo "https://${2:+$2@}${HOST[$ca]}:${PORT[$ca]}"; }

# Registers $2 at org $1's CA with its secret $3 and the flags $4...: the secret as
# FABRIC_CA_CLIENT_ID_SECRET, which fabric-ca-client reads for --id.secret.
ca_register() {
  local org=$1 name=$2 secret=$3 url; shift 3
  url=$(ca_url "$org")
  FABRIC_CA_CLIENT_ID_SECRET=$secret ca_client "$org" register --id.name "$name" "$@" -u "$url"
}

# Enrolls $2 at org $1's CA with its secret $3 and the flags $4...: the enrollment secret has no
# flag or variable of its own (only the URL's name:secret carries it), so the whole URL goes as
# FABRIC_CA_CLIENT_URL, which fabric-ca-client reads for -u.
ca_enroll() {
  local org=$1 name=$2 secret=$3 url; shift 3
  url=$(ca_url "$org" "$name:$secret")
  FABRIC_CA_CLIENT_URL=$url ca_client "$org" enroll "$@"
}

start_ca() {
  local ca=$1 org=${NODE_ORG[$1]}
  write_launcher "$ca"
  if [ ! -f "${STATE[$ca]}/ca-cert.pem" ]; then
    # The first start initialises the CA with its bootstrap registrar, its secret in the
    # environment (FABRIC_CA_SERVER_BOOT is -b's), not on the command line.
    local boot; boot=registrar:$(secret_of "$ca.registrar")
    ca_init_command "$ca"
    FABRIC_CA_SERVER_BOOT=$boot "${CA_INIT[@]}" 2>&1 | redact_secrets >>"$(log_file "$ca")" || node_failed "$ca" "could not be initialised"
  fi
  [ -f "${STATE[$ca]}/tls/server.crt" ] || issue_ca_tls "$ca"
  start_node "$ca" "${HOST[$ca]}:${PORT[$ca]}"
  mkdir -p "$(org_dir "$org")"
  cp "${STATE[$ca]}/ca-cert.pem" "$(org_ca_cert "$org")"
}

# The TLS certificate of CA $1 (server and operations listeners), signed with the CA's own key
# as Fabric CA's self-made one would be, but at a path the launcher can name before the first
# start (Fabric CA writes its own under a hashed key name, at start).
issue_ca_tls() {
  local ca=$1 home=${STATE[$1]} key pub k host=IP
  [[ ${HOST[$1]} =~ ^[0-9.]+$ ]] || host=DNS
  pub=$(openssl x509 -in "$home/ca-cert.pem" -noout -pubkey)
  for k in "$home"/msp/keystore/*_sk; do
    [ "$(openssl pkey -in "$k" -pubout 2>/dev/null)" = "$pub" ] && key=$k
  done
  [ -n "${key:-}" ] || node_failed "$ca" "has no key for its CA certificate in $home/msp/keystore"
  mkdir -p "$home/tls"
  openssl ecparam -name prime256v1 -genkey -noout | openssl pkcs8 -topk8 -nocrypt -out "$home/tls/server.key"
  openssl req -new -key "$home/tls/server.key" -subj "/CN=$ca" |
    openssl x509 -req -CA "$home/ca-cert.pem" -CAkey "$key" -set_serial "0x$(openssl rand -hex 16)" \
      -days 3650 -sha256 -out "$home/tls/server.crt" -extfile <(printf '%s\n' \
        "subjectAltName=DNS:$ca,DNS:localhost,$host:${HOST[$ca]}" "basicConstraints=critical,CA:FALSE" \
        "keyUsage=critical,digitalSignature" "extendedKeyUsage=serverAuth") 2>>"$(log_file "$ca")" ||
    node_failed "$ca" "could not be issued its TLS certificate"
}

# NodeOUs: an identity's role in its org comes from the OU Fabric CA writes from its type.
write_node_ous() {
  cat >"$1/config.yaml" <<'YAML'
NodeOUs:
  Enable: true
  ClientOUIdentifier: {Certificate: cacerts/ca.pem, OrganizationalUnitIdentifier: client}
  PeerOUIdentifier: {Certificate: cacerts/ca.pem, OrganizationalUnitIdentifier: peer}
  AdminOUIdentifier: {Certificate: cacerts/ca.pem, OrganizationalUnitIdentifier: admin}
  OrdererOUIdentifier: {Certificate: cacerts/ca.pem, OrganizationalUnitIdentifier: orderer}
YAML
}

# fabric-ca-client names files after the CA's address and the key's hash; give them fixed names.
tidy_msp() {
  local msp=$1
  mv "$msp"/cacerts/*.pem "$msp/cacerts/ca.pem"
  mv "$msp"/keystore/*_sk "$msp/keystore/priv_sk"
  write_node_ous "$msp"
}

# Registers and enrolls $name of $org: msp/ always, tls/ for nodes and admins (a TLS client
# certificate: osnadmin needs one for the orderer admin, peers for mutual TLS if turned on).
enroll() {
  local org=$1 name=$2 type=$3 attrs=$4 dir=$5 hosts=$6
  local secret; secret=$(secret_of "$org.$name")
  local attr_flag=()
  if [ "$attrs" != - ]; then
    # Every attribute goes into the enrollment certificate (:ecert), where the chaincode reads it.
    attr_flag=(--id.attrs "$(echo "$attrs" | sed 's/\(,\|$\)/:ecert\1/g')")
  fi
  ca_register "$org" "$name" "$secret" --id.type "$type" "${attr_flag[@]}"
  ca_enroll "$org" "$name" "$secret" --mspdir "$dir/msp" --csr.hosts "$hosts"
  tidy_msp "$dir/msp"
  if [ "$type" != client ]; then
    ca_enroll "$org" "$name" "$secret" --mspdir "$dir/tls" --enrollment.profile tls --csr.hosts "$hosts"
    cp "$dir"/tls/signcerts/cert.pem "$dir/tls/server.crt"
    cp "$dir"/tls/keystore/*_sk "$dir/tls/server.key"
    cp "$(org_ca_cert "$org")" "$dir/tls/ca.crt"
  fi
}

# Chaincode server $1's TLS identity from its own org's CA (each org runs its own servers):
# registered as a client, enrolled with the TLS profile only, so it never holds an enrollment
# certificate that could sign as a member of the org.
enroll_chaincode_server() {
  local n=$1 org=${NODE_ORG[$1]} dir secret id
  dir=$(org_dir "$org")/chaincode/$(chaincode_of "$n"); id=chaincode-$(chaincode_of "$n")
  secret=$(secret_of "$org.$id")
  ca_register "$org" "$id" "$secret" --id.type client
  ca_enroll "$org" "$id" "$secret" --mspdir "$dir/tls" --enrollment.profile tls --csr.hosts "$n,${HOST[$n]},localhost"
  cp "$dir"/tls/signcerts/cert.pem "$dir/tls/server.crt"
  cp "$dir"/tls/keystore/*_sk "$dir/tls/server.key"
}

# PEM text as one JSON string (newlines escaped).
json_pem() { awk '{printf "%s\\n", $0}' "$1"; }

# The ccaas builder's template values of peer $1 (CHAINCODE_AS_A_SERVICE_BUILDER_CONFIG), which
# fill in the one package every org installs (deploy.sh): where its own org's server of each
# chaincode listens (<chaincode>_address), the CA that server's certificate must come from (its
# org's), and the peer's TLS key and certificate, shown to the server as its client identity.
write_builder_config() {
  local p=$1 org=${NODE_ORG[$1]} d n addresses=""
  d=$(node_dir "$p")
  for n in $(org_nodes_of chaincode "$org"); do addresses+="\"$(chaincode_of "$n")_address\":\"${HOST[$n]}:${PORT[$n]}\","; done
  printf '{%s"chaincode_root_cert":"%s","client_key":"%s","client_cert":"%s"}\n' "$addresses" "$(json_pem "$(org_ca_cert "$org")")" \
    "$(json_pem "$d/tls/server.key")" "$(json_pem "$d/tls/server.crt")" >"$d/tls/ccaas-builder.json"
}

# The only clients org $1's chaincode servers accept: its own peers' TLS certificates.
write_chaincode_clients() {
  local org=$1 dir p; dir=$(org_dir "$org")/chaincode
  mkdir -p "$dir"
  : >"$dir/peers.pem"
  for p in $(org_nodes_of peer "$org"); do cat "$(node_dir "$p")/tls/server.crt" >>"$dir/peers.pem"; done
}

org_msp() {
  local org=$1 msp; msp=$(org_dir "$org")/msp
  mkdir -p "$msp/cacerts" "$msp/tlscacerts"
  cp "$(org_ca_cert "$org")" "$msp/cacerts/ca.pem"
  cp "$(org_ca_cert "$org")" "$msp/tlscacerts/ca.pem"
  write_node_ous "$msp"
}

# The connection file (the format crates/client/src/connection.rs reads) of one client identity.
write_connection_file() {
  local org=$1 name=$2 dir peer
  dir=$(user_dir "$org" "$name"); peer=$(gateway_peer_of "$org")
  cat >"$dir/connection.json" <<JSON
{
  "peerEndpoint": "${HOST[$peer]}:${PORT[$peer]}",
  "hostOverride": "$peer",
  "tlsCaCertPath": "$(ca_cert_seen_by "$org" "${NODE_ORG[$peer]}")",
  "mspId": "${MSP_OF[$org]}",
  "certPath": "msp/signcerts/cert.pem",
  "keyPath": "msp/keystore/priv_sk"
}
JSON
}

# Org $1's own material, made with its own CA and kept in its own folder ($NET/crypto/<org>): the
# CA started, its MSP, its nodes' identities and TLS certificates, its identities of
# identities.conf with their connection files.
org_crypto() {
  local org=$1 n o name type attrs
  start_ca "$(ca_of "$org")"
  ca_enroll "$org" registrar "$(secret_of "$(ca_of "$org").registrar")"
  org_msp "$org"
  for n in $(org_nodes_of orderer "$org") $(org_nodes_of peer "$org"); do
    enroll "$org" "$n" "${KIND[$n]}" - "$(node_dir "$n")" "$n,${HOST[$n]},localhost"
    [ "${KIND[$n]}" = orderer ] || write_builder_config "$n"
  done
  while read -r o name type attrs; do
    [ "$o" = "$org" ] || continue
    enroll "$org" "$name" "$type" "$attrs" "$(user_dir "$org" "$name")" "$name"
    write_connection_file "$org" "$name"
  done <"$FN_DIR/identities.conf"
}

# Org $1's own step, on its own host: its material made with its own CA (org_crypto) and its
# chaincode servers' TLS identities (each peer org runs its own), then what it hands over written
# to its exchange folder.
org_init() {
  local org=$1 n
  org_crypto "$org"
  for n in $(org_nodes_of chaincode "$org"); do enroll_chaincode_server "$n"; done
  [ -z "$(org_nodes_of peer "$org")" ] || write_chaincode_clients "$org"
  write_org_definition "$org"
}

# What org $1 hands to the others, as consortium admins would mail it (no key), in its exchange
# folder: its MSP folder (CA and TLS CA certificates, NodeOUs), its admin's certificate, its
# definition for the channel with its anchor peers (configtxgen -printOrg), and the orderer
# org's also its consenters' certificates.
write_org_definition() {
  local org=$1 msp=${MSP_OF[$1]} ex; ex=$(exchange_dir "$1")
  mkdir -p "$ex"
  cp -r "$(org_dir "$org")/msp" "$ex/msp"
  cp "$(user_dir "$org" admin)/msp/signcerts/cert.pem" "$ex/admin-cert.pem"
  [ "$org" != orderer ] || write_consenters
  { echo "Organizations:"; org_block "$org"; } >"$ex/configtx.yaml"
  "$FABRIC_BIN/configtxgen" -configPath "$ex" -printOrg "$msp" >"$ex/$msp.json" 2>>"$(log_file configtxgen)" ||
    { tail -n 5 "$(log_file configtxgen)" >&2; fail "configtxgen could not print $msp's definition (log: $(log_file configtxgen))"; }
}

# Each orderer's TLS certificate (the consenters' in Raft and SmartBFT) and enrolment
# certificate (SmartBFT's consenter identity), as the channel's genesis block needs them.
write_consenters() {
  local o
  mkdir -p "$(exchange_dir orderer)/consenters"
  for o in $(nodes_of orderer); do
    cp "$(node_dir "$o")/tls/server.crt" "$(consenter_cert "$o" tls)"
    cp "$(node_dir "$o")/msp/signcerts/cert.pem" "$(consenter_cert "$o" identity)"
  done
}
consenter_cert() { echo "$(exchange_dir orderer)/consenters/$1-$2.pem"; }
