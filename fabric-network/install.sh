#!/usr/bin/env bash
# Builds the pinned Hyperledger Fabric release (v3.1.5) from its official source tarball, the
# chaincode-as-a-service external builder and Fabric CA v1.5.21, into a cache outside the clone:
#   ${SKILLCHAIN_FABRIC_HOME:-~/.cache/skillchain/fabric-3.1.5}/bin      peer, orderer, configtxgen, ...
#   ${SKILLCHAIN_FABRIC_HOME:-~/.cache/skillchain/fabric-3.1.5}/builder  bin/{detect,build,release}
#   ${SKILLCHAIN_FABRIC_HOME:-~/.cache/skillchain/fabric-3.1.5}/config   the release's sampleconfig/
# Each part is skipped when it is already built at the pinned version.
#
# The source: $FABRIC_SRC_TARBALL, else ../shared/fabric/fabric-3.1.5-src.tar.gz beside the clone.
# Its SHA-256 is checked before anything is built. On a machine with internet and without the
# tarball, set SKILLCHAIN_FABRIC_DOWNLOAD=1 to fetch the tag's source archive from GitHub instead
# (that route cannot be tested on the machines this project is developed on: they reach package
# registries only; GitHub's archive is not byte-identical to the vendored tarball, so its checksum
# is not checked, but it has the same vendor/ tree and builds offline the same way).
set -euo pipefail

FABRIC_VERSION=3.1.5
FABRIC_COMMIT=86c1172bec37e6590c6b1ae6f847833df48d65fc
FABRIC_SHA256=db44e2c416d261aa31d5156da3c5eef1698b615ab1f4b32baeccff23cf596aa9
CA_VERSION=1.5.21

here=$(cd "$(dirname "$0")" && pwd)
home=${SKILLCHAIN_FABRIC_HOME:-$HOME/.cache/skillchain/fabric-$FABRIC_VERSION}
tarball=${FABRIC_SRC_TARBALL:-$here/../../shared/fabric/fabric-$FABRIC_VERSION-src.tar.gz}
started=$SECONDS
say() { printf '[install %4ds] %s\n' "$((SECONDS - started))" "$*" >&2; }
fail() { printf 'install.sh: %s\n' "$*" >&2; exit 1; }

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

source_dir() {
  local work=$1
  if [ -f "$tarball" ]; then
    say "checking $(basename "$tarball") against its pinned SHA-256"
    echo "$FABRIC_SHA256  $tarball" | sha256sum -c --quiet - ||
      fail "$tarball does not have the SHA-256 of the official v$FABRIC_VERSION source ($FABRIC_SHA256)"
    tar xzf "$tarball" -C "$work"
  elif [ "${SKILLCHAIN_FABRIC_DOWNLOAD:-0}" = 1 ]; then
    say "downloading the v$FABRIC_VERSION source archive from GitHub (untested route, see the header)"
    curl -fsSL "https://github.com/hyperledger/fabric/archive/refs/tags/v$FABRIC_VERSION.tar.gz" | tar xz -C "$work"
  else
    fail "the Fabric v$FABRIC_VERSION source is missing. Put the official source tarball (git archive --prefix=fabric-$FABRIC_VERSION/ v$FABRIC_VERSION of github.com/hyperledger/fabric, commit $FABRIC_COMMIT) at
  $tarball
or point FABRIC_SRC_TARBALL at it; with internet access, SKILLCHAIN_FABRIC_DOWNLOAD=1 fetches the tag's archive from GitHub."
  fi
  echo "$work/fabric-$FABRIC_VERSION"
}

if fabric_built; then
  say "Fabric v$FABRIC_VERSION already built in $home (skipped)"
else
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  src=$(source_dir "$work")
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

if ca_built; then
  say "Fabric CA v$CA_VERSION already built (skipped)"
else
  say "building fabric-ca-server and fabric-ca-client v$CA_VERSION (Go module proxy, cgo for sqlite; ~3 min)"
  t=$SECONDS
  dir=$(go mod download -json "github.com/hyperledger/fabric-ca@v$CA_VERSION" | sed -n 's/^\s*"Dir": "\(.*\)",$/\1/p')
  [ -d "$dir" ] || fail "go mod download github.com/hyperledger/fabric-ca@v$CA_VERSION gave no module folder"
  cawork=$(mktemp -d)
  cp -r "$dir" "$cawork/ca" && chmod -R u+w "$cawork/ca"
  (cd "$cawork/ca" && GOFLAGS="-mod=mod -buildvcs=false" go build \
    -ldflags "-X github.com/hyperledger/fabric-ca/lib/metadata.Version=$CA_VERSION" \
    -o "$home/bin/" ./cmd/fabric-ca-server ./cmd/fabric-ca-client)
  rm -rf "$cawork"
  ca_built || fail "fabric-ca-server was built but does not report version $CA_VERSION"
  say "  done in $((SECONDS - t)) s"
fi
say "ready: $home (took $((SECONDS - started)) s)"
