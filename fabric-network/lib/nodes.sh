# Every node's launcher, one function per kind: the script that network.sh writes to the node's
# state folder (run.sh) and starts, which sets the node's environment and execs its binary (so
# the pid recorded is the node's own). `network.sh render NODE` prints the same script, secrets
# redacted, without starting anything: read what runs.

# The launch script of node $1 on stdout. A chaincode server's also takes the package id ($2)
# and the server binary ($3) that deploy chose.
launcher() {
  case "${KIND[$1]}" in
    ca) ca_launcher "$1" ;;
    orderer) orderer_launcher "$1" ;;
    peer) peer_launcher "$1" ;;
    chaincode) chaincode_launcher "$@" ;;
  esac
}

write_launcher() {
  mkdir -p "${STATE[$1]}"
  launcher "$@" >"${STATE[$1]}/run.sh"
}

ca_launcher() {
  local ca=$1 org=${NODE_ORG[$1]} tls=${STATE[$1]}/tls
  cat <<RUN
# Fabric CA of $org, its TLS certificate the one crypto.sh issued from the CA's key (for both
# listeners). Operations (health, metrics) over mutual TLS: only identities of its org. These
# variables are the names Fabric CA 1.5 reads (its config file's clientAuthRequired and
# clientRootCAs keys are not read).
export FABRIC_CA_SERVER_OPERATIONS_TLS_ENABLED=true
export FABRIC_CA_SERVER_OPERATIONS_TLS_CERT_FILE="$tls/server.crt"
export FABRIC_CA_SERVER_OPERATIONS_TLS_KEY_FILE="$tls/server.key"
export FABRIC_CA_SERVER_OPERATIONS_TLS_CLIENTCERTREQUIRED=true
export FABRIC_CA_SERVER_OPERATIONS_TLS_CLIENTCACERTFILES="${STATE[$ca]}/ca-cert.pem"
# --address: it would listen on every interface by default.
exec $(on_host_prefix "$ca")"$FABRIC_BIN/fabric-ca-server" start --home "${STATE[$ca]}" \\
  --tls.enabled --tls.certfile "$tls/server.crt" --tls.keyfile "$tls/server.key" \\
  --address ${HOST[$ca]} --port ${PORT[$ca]} \\
  --operations.listenaddress ${HOST[$ca]}:${OPS[$ca]} \\
  --csr.cn $ca --csr.hosts "$ca,${HOST[$ca]},localhost"
RUN
}

# CA_INIT: the command that initialises CA $1 before its first start (an array, which render
# prints). The bootstrap registrar, registrar:SECRET, is not in it: start_ca passes it as
# FABRIC_CA_SERVER_BOOT (-b's variable), since argv is readable by every local user.
ca_init_command() {
  local ca=$1
  CA_INIT=("$FABRIC_BIN/fabric-ca-server" init --home "${STATE[$ca]}"
    --tls.enabled --csr.cn "$ca" --csr.hosts "$ca,${HOST[$ca]},localhost")
}

orderer_launcher() {
  local o=$1 d; d=$(node_dir "$1")
  cat <<RUN
# Orderer $o: the release's orderer.yaml, with these overrides.
export FABRIC_CFG_PATH="$NET/config"
export FABRIC_LOGGING_SPEC='$NODE_LOGGING_SPEC'
export FABRIC_LOGGING_FORMAT='$NODE_LOGGING_FORMAT'
export ORDERER_GENERAL_LISTENADDRESS=${HOST[$o]}
export ORDERER_GENERAL_LISTENPORT=${PORT[$o]}
export ORDERER_GENERAL_LOCALMSPID=OrdererMSP
export ORDERER_GENERAL_LOCALMSPDIR="$d/msp"
export ORDERER_GENERAL_TLS_ENABLED=true
export ORDERER_GENERAL_TLS_CERTIFICATE="$d/tls/server.crt"
export ORDERER_GENERAL_TLS_PRIVATEKEY="$d/tls/server.key"
export ORDERER_GENERAL_TLS_ROOTCAS="[$d/tls/ca.crt]"
# Consensus traffic shares the general listener (no separate cluster port), mutual TLS with the
# node's own TLS certificate.
export ORDERER_GENERAL_CLUSTER_CLIENTCERTIFICATE="$d/tls/server.crt"
export ORDERER_GENERAL_CLUSTER_CLIENTPRIVATEKEY="$d/tls/server.key"
export ORDERER_GENERAL_CLUSTER_ROOTCAS="[$d/tls/ca.crt]"
export ORDERER_FILELEDGER_LOCATION="${STATE[$o]}/ledger"
export ORDERER_CONSENSUS_WALDIR="${STATE[$o]}/etcdraft/wal"
export ORDERER_CONSENSUS_SNAPDIR="${STATE[$o]}/etcdraft/snapshot"
# Its own ports: the defaults (9443 for both admin and a peer's operations) clash on one host.
# Operations (health, metrics, log levels) over mutual TLS: only identities of the node's org.
export ORDERER_OPERATIONS_LISTENADDRESS=${HOST[$o]}:${OPS[$o]}
export ORDERER_OPERATIONS_TLS_ENABLED=true
export ORDERER_OPERATIONS_TLS_CERTIFICATE="$d/tls/server.crt"
export ORDERER_OPERATIONS_TLS_PRIVATEKEY="$d/tls/server.key"
export ORDERER_OPERATIONS_TLS_CLIENTAUTHREQUIRED=true
export ORDERER_OPERATIONS_TLS_CLIENTROOTCAS="[$d/tls/ca.crt]"
# Metrics on that listener (network.sh leader reads consensus's is_leader there).
export ORDERER_METRICS_PROVIDER=prometheus
export ORDERER_ADMIN_LISTENADDRESS=${HOST[$o]}:${ADMIN[$o]}
# The channel participation API (osnadmin) over mutual TLS: only the orderer org's admin.
export ORDERER_ADMIN_TLS_ENABLED=true
export ORDERER_ADMIN_TLS_CERTIFICATE="$d/tls/server.crt"
export ORDERER_ADMIN_TLS_PRIVATEKEY="$d/tls/server.key"
export ORDERER_ADMIN_TLS_CLIENTAUTHREQUIRED=true
export ORDERER_ADMIN_TLS_CLIENTROOTCAS="[$d/tls/ca.crt]"
exec $(on_host_prefix "$o")"$FABRIC_BIN/orderer"
RUN
}

peer_launcher() {
  local p=$1 d; d=$(node_dir "$1")
  local org=${NODE_ORG[$p]}
  cat <<RUN
# Peer $p of ${MSP_OF[$org]}: the release's core.yaml (externalBuilders and vm.endpoint changed,
# see network.sh), with these overrides.
export FABRIC_CFG_PATH="$NET/config"
export FABRIC_LOGGING_SPEC='$NODE_LOGGING_SPEC'
export FABRIC_LOGGING_FORMAT='$NODE_LOGGING_FORMAT'
export CORE_PEER_ID=$p
export CORE_PEER_LOCALMSPID=${MSP_OF[$org]}
export CORE_PEER_MSPCONFIGPATH="$d/msp"
export CORE_PEER_LISTENADDRESS=${HOST[$p]}:${PORT[$p]}
export CORE_PEER_ADDRESS=${HOST[$p]}:${PORT[$p]}
export CORE_PEER_CHAINCODELISTENADDRESS=${HOST[$p]}:${CC[$p]}
export CORE_PEER_CHAINCODEADDRESS=${HOST[$p]}:${CC[$p]}
# One peer per org: it bootstraps gossip from itself and is its org's anchor.
export CORE_PEER_GOSSIP_BOOTSTRAP=${HOST[$p]}:${PORT[$p]}
export CORE_PEER_GOSSIP_EXTERNALENDPOINT=${HOST[$p]}:${PORT[$p]}
# The first contact with the other org's anchor fails while it has not joined the channel yet;
# the sample's 25s before the next try is most of a bring-up's time.
export CORE_PEER_GOSSIP_RECONNECTINTERVAL=2s
# A chaincode server that is up registers within milliseconds of the peer's dial; one that answers
# as another package (a redeploy between its servers' restart and the new definition's commit)
# never does, and the default 300 s stalled every call of that chaincode for five minutes (seen
# live: org add while intents flowed, after a redeploy). Calls fail fast instead and are retried.
export CORE_CHAINCODE_STARTUPTIMEOUT=15s
export CORE_PEER_TLS_ENABLED=true
export CORE_PEER_TLS_CERT_FILE="$d/tls/server.crt"
export CORE_PEER_TLS_KEY_FILE="$d/tls/server.key"
export CORE_PEER_TLS_ROOTCERT_FILE="$d/tls/ca.crt"
# Operations (health, metrics, log levels) over mutual TLS: only identities of the peer's org.
export CORE_OPERATIONS_LISTENADDRESS=${HOST[$p]}:${OPS[$p]}
export CORE_OPERATIONS_TLS_ENABLED=true
export CORE_OPERATIONS_TLS_CERT_FILE="$d/tls/server.crt"
export CORE_OPERATIONS_TLS_KEY_FILE="$d/tls/server.key"
export CORE_OPERATIONS_TLS_CLIENTAUTHREQUIRED=true
export CORE_OPERATIONS_TLS_CLIENTROOTCAS_FILES="$d/tls/ca.crt"
# The client certificate this peer shows the chaincode servers (mutual TLS, CCaaS): its own TLS
# certificate, filled into the package's connection.json by the ccaas builder (crypto.sh).
export CHAINCODE_AS_A_SERVICE_BUILDER_CONFIG="\$(cat "$d/tls/ccaas-builder.json")"
export CORE_PEER_FILESYSTEMPATH="${STATE[$p]}/ledger"
export CORE_LEDGER_SNAPSHOTS_ROOTDIR="${STATE[$p]}/snapshots"
exec $(on_host_prefix "$p")"$FABRIC_BIN/peer" node start
RUN
}

chaincode_launcher() {
  local n=$1 package_id=$2 bin=$3 dir
  dir=$(org_dir "${NODE_ORG[$1]}")/chaincode
  cat <<RUN
# ${MSP_OF[${NODE_ORG[$n]}]}'s own $(chaincode_of "$n") chaincode server (CCaaS): only its org's peer dials it,
# at the address the peer fills into the package (its ccaas builder config, crypto.sh).
export CORE_CHAINCODE_ID_NAME="$package_id"
export CHAINCODE_SERVER_ADDRESS=${HOST[$n]}:${PORT[$n]}
# Mutual TLS (chaincode/src/tls.rs): a certificate of the org's CA, and only its own peers'.
export CHAINCODE_TLS_DISABLED=false
export CHAINCODE_TLS_CERT="$dir/$(chaincode_of "$n")/tls/server.crt"
export CHAINCODE_TLS_KEY="$dir/$(chaincode_of "$n")/tls/server.key"
export CHAINCODE_CLIENT_CA_CERT="$(org_ca_cert "${NODE_ORG[$n]}")"
export CHAINCODE_CLIENT_CERTS="$dir/peers.pem"
$(sed 's/^/export /' "$NET/chaincode.env" 2>/dev/null)
exec $(on_host_prefix "$n")"$bin"
RUN
}

# What node $1 runs, as its launcher says, with every secret replaced by <redacted>: a
# registrar's secret, and the value of any variable named like a password, secret, token or API
# key. (Key files appear as their paths, never their contents.)
render_node() {
  local n=$1 of=""
  [ "${NODE_ORG[$n]}" = - ] || of=" of ${MSP_OF[${NODE_ORG[$n]}]}"
  echo "# $n (${KIND[$n]}$of): the launcher network.sh writes to ${STATE[$n]}/run.sh; not started"
  case "${KIND[$n]}" in
    ca)
      ca_init_command "$n"
      echo "# before its first start: FABRIC_CA_SERVER_BOOT=registrar:<redacted> $(printf '%q ' "${CA_INIT[@]}")"
      launcher "$n" ;;
    chaincode)
      local package_id
      package_id=$(sed -n 's/^export CORE_CHAINCODE_ID_NAME="\(.*\)"$/\1/p' "${STATE[$n]}/run.sh" 2>/dev/null || true)
      launcher "$n" "${package_id:-<package id: set by network.sh deploy>}" "$(chaincode_bin "$(chaincode_of "$n")")" ;;
    *) launcher "$n" ;;
  esac | sed -E -e 's/(registrar:)[^" ]+/\1<redacted>/g' \
    -e 's/^(export [A-Z0-9_]*(PASSWORD|SECRET|TOKEN|APIKEY|API_KEY)[A-Z0-9_]*=).*/\1<redacted>/'
}
