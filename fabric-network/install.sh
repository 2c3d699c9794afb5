#!/usr/bin/env bash
# Builds the pinned Hyperledger Fabric release (v3.1.5) from its official source tarball, the
# chaincode-as-a-service external builder, Fabric CA v1.5.21 and Toxiproxy v2.11.0 (the faults
# between hosts of `network.sh up --hosts --links toxiproxy`: this machine's kernel has no netem),
# into a cache outside the clone:
#   ${SKILLCHAIN_FABRIC_HOME:-~/.cache/skillchain/fabric-3.1.5}/bin      peer, orderer, configtxgen, ...
#   ${SKILLCHAIN_FABRIC_HOME:-~/.cache/skillchain/fabric-3.1.5}/builder  bin/{detect,build,release}
#   ${SKILLCHAIN_FABRIC_HOME:-~/.cache/skillchain/fabric-3.1.5}/config   the release's sampleconfig/
# Each part is skipped when it is already built at the pinned version.
#
#   install.sh [--without-toxiproxy]      (the demo runs on one host: it needs no Toxiproxy)
#
# The source: fabric-src.sh (the tarball from $FABRIC_SRC_TARBALL, $SKILLCHAIN_FABRIC_SRC or
# ../shared/fabric/, its SHA-256 checked; else the commit's archive from GitHub, its files checked
# against a pinned tree SHA-256), unpacked before anything is built.
set -euo pipefail

FABRIC_VERSION=3.1.5
FABRIC_COMMIT=86c1172bec37e6590c6b1ae6f847833df48d65fc
CA_VERSION=1.5.21
TOXIPROXY_VERSION=2.11.0

here=$(cd "$(dirname "$0")" && pwd)
home=${SKILLCHAIN_FABRIC_HOME:-$HOME/.cache/skillchain/fabric-$FABRIC_VERSION}
started=$SECONDS
say() { printf '[install %4ds] %s\n' "$((SECONDS - started))" "$*" >&2; }
fail() { printf 'install.sh: %s\n' "$*" >&2; exit 1; }

toxiproxy=1
case "${1:-}" in
  '') ;;
  --without-toxiproxy) toxiproxy=0 ;;
  *) fail "unknown option '$1' (--without-toxiproxy, or nothing)" ;;
esac
command -v go >/dev/null || fail "Go is needed to build Fabric (https://go.dev/dl/, go >= 1.23)"
mkdir -p "$home/bin" "$home/builder/bin"

# A binary counts as built when it answers the pinned version.
fabric_built() {
  [ -x "$home/bin/peer" ] && "$home/bin/peer" version 2>/dev/null | grep -q "Version: $FABRIC_VERSION\$" &&
    for b in orderer configtxgen configtxlator osnadmin discover; do [ -x "$home/bin/$b" ] || return 1; done &&
    for b in detect build release; do [ -x "$home/builder/bin/$b" ] || return 1; done &&
    [ -f "$home/config/core.yaml" ] && [ -f "$home/config/orderer.yaml" ] && [ -f "$home/config/configtx.yaml" ]
}
ca_built() {
  [ -x "$home/bin/fabric-ca-server" ] && [ -x "$home/bin/fabric-ca-client" ] &&
    "$home/bin/fabric-ca-server" version 2>/dev/null | grep -q "Version: v\?$CA_VERSION"
}

if fabric_built; then
  say "Fabric v$FABRIC_VERSION already built in $home (skipped)"
else
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  src=$(bash "$here/fabric-src.sh" "$work")
  say "building peer, orderer, configtxgen, configtxlator, osnadmin, discover (vendored, offline; ~75 s on 2 cores)"
  t=$SECONDS
  ldflags="-X github.com/hyperledger/fabric/common/metadata.Version=$FABRIC_VERSION -X github.com/hyperledger/fabric/common/metadata.CommitSHA=${FABRIC_COMMIT:0:7}"
  (cd "$src" && GOFLAGS=-mod=vendor GOPROXY=off go build -buildvcs=false -ldflags "$ldflags" -o "$home/bin/" \
    ./cmd/peer ./cmd/orderer ./cmd/configtxgen ./cmd/configtxlator ./cmd/osnadmin ./cmd/discover)
  say "  done in $((SECONDS - t)) s"
  say "building the chaincode-as-a-service builder (its own Go module: two small modules from the proxy)"
  t=$SECONDS
  (cd "$src/ccaas_builder" && env -u GOFLAGS GOFLAGS=-buildvcs=false go build -o "$home/builder/bin/" ./cmd/detect ./cmd/build ./cmd/release)
  say "  done in $((SECONDS - t)) s"
  rm -rf "$home/config" && cp -r "$src/sampleconfig" "$home/config"
  fabric_built || fail "the build finished but $home/bin/peer does not report version $FABRIC_VERSION"
  say "Fabric: $("$home/bin/peer" version | sed -n 's/^ *Version: //p') in $home/bin"
fi

# The folder of Go module MODULE@VERSION, downloaded through the module proxy (read-only).
module_dir() {
  local dir
  dir=$(go mod download -json "$1" | sed -n 's/^\s*"Dir": "\(.*\)",$/\1/p')
  [ -d "$dir" ] || fail "go mod download $1 gave no module folder"
  echo "$dir"
}

if ca_built; then
  say "Fabric CA v$CA_VERSION already built (skipped)"
else
  say "building fabric-ca-server and fabric-ca-client v$CA_VERSION (Go module proxy, cgo for sqlite; ~3 min)"
  t=$SECONDS
  dir=$(module_dir "github.com/hyperledger/fabric-ca@v$CA_VERSION")
  cawork=$(mktemp -d)
  cp -r "$dir" "$cawork/ca" && chmod -R u+w "$cawork/ca"
  (cd "$cawork/ca" && GOFLAGS="-mod=mod -buildvcs=false" go build \
    -ldflags "-X github.com/hyperledger/fabric-ca/lib/metadata.Version=$CA_VERSION" \
    -o "$home/bin/" ./cmd/fabric-ca-server ./cmd/fabric-ca-client)
  rm -rf "$cawork"
  ca_built || fail "fabric-ca-server was built but does not report version $CA_VERSION"
  say "  done in $((SECONDS - t)) s"
fi
toxiproxy_built() {
  [ -x "$home/bin/toxiproxy-server" ] && [ -x "$home/bin/toxiproxy-cli" ] &&
    "$home/bin/toxiproxy-server" -version 2>/dev/null | grep -q "$TOXIPROXY_VERSION"
}
if [ "$toxiproxy" = 0 ]; then
  say "Toxiproxy not asked for (--without-toxiproxy)"
elif toxiproxy_built; then
  say "Toxiproxy v$TOXIPROXY_VERSION already built (skipped)"
else
  say "building toxiproxy-server and toxiproxy-cli v$TOXIPROXY_VERSION (Go module proxy; ~1 min)"
  t=$SECONDS
  dir=$(module_dir "github.com/Shopify/toxiproxy/v2@v$TOXIPROXY_VERSION")
  (cd "$dir" && GOFLAGS="-mod=readonly -buildvcs=false" go build \
    -ldflags "-X github.com/Shopify/toxiproxy/v2.Version=$TOXIPROXY_VERSION" \
    -o "$home/bin/toxiproxy-server" ./cmd/server &&
    GOFLAGS="-mod=readonly -buildvcs=false" go build \
    -ldflags "-X github.com/Shopify/toxiproxy/v2.Version=$TOXIPROXY_VERSION" \
    -o "$home/bin/toxiproxy-cli" ./cmd/cli)
  toxiproxy_built || fail "toxiproxy-server was built but does not report version $TOXIPROXY_VERSION"
  say "  done in $((SECONDS - t)) s"
fi
say "ready: $home (took $((SECONDS - started)) s)"
