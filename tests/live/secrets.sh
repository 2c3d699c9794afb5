# exposed_secrets DIR: lists (one per line, with its mode) every secret file under DIR that
# anyone but its owner may read, or whose folder anyone but its owner may enter; returns 1 if
# there is one. Secrets: private keys (keystores, *_sk, *.key, key.pem, the CAs' Idemix issuer
# keys), a peer's ccaas builder config (its TLS key, shown to the chaincode servers), the
# network's passwords (secrets/), and what Fabric CA keeps beside them — its server
# config (the registrar's password), its database and its client configs (the enrollment URL
# with a password). Certificates and connection files (which only name key paths) may be read.
exposed_secrets() {
  local dir=$1 file folder found=0
  while IFS= read -r -d '' file; do
    folder=$(dirname "$file")
    if [ -n "$(find "$file" -maxdepth 0 -perm /077)" ]; then
      echo "$file (mode $(stat -c %a "$file"), not 600)"
      found=1
    elif [ -n "$(find "$folder" -maxdepth 0 -perm /077)" ]; then
      echo "$file (in $folder, mode $(stat -c %a "$folder"), not 700)"
      found=1
    fi
  done < <(find "$dir" -type f \( -path '*/keystore/*' -o -path '*/secrets/*' \
    -o -name '*_sk' -o -name '*.key' -o -name 'key.pem' \
    -o -name 'IssuerSecretKey' -o -name 'IssuerRevocationPrivateKey' \
    -o -name 'fabric-ca-server-config.yaml' -o -name 'fabric-ca-server.db' \
    -o -name 'fabric-ca-client-config.yaml' -o -name 'ccaas-builder.json' \) -print0)
  return "$found"
}
