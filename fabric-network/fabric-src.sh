#!/usr/bin/env bash
# Unpacks Hyperledger Fabric v3.1.5's source into WORK and prints the source folder, for
# install.sh. The source, the first of:
#   $FABRIC_SRC_TARBALL       the official source tarball (fabric-3.1.5-src.tar.gz) itself
#   $SKILLCHAIN_FABRIC_SRC    a folder holding fabric-3.1.5-src.tar.gz (when set, no other place is tried)
#   ../shared/fabric/         beside the clone
# each checked against the tarball's pinned SHA-256; else the tag's commit downloaded from GitHub
# ($SKILLCHAIN_FABRIC_URL: a mirror of that archive), checked by the pinned SHA-256 of its file
# tree (GitHub's archive is not byte-identical to the tarball, but it has the same files; the
# tarball leaves out docs/, vagrant/ and images/, so they are left out here too). The download
# route is untested on the machines this project is built on, which reach package registries
# only; and the Go module proxy does not serve github.com/hyperledger/fabric at v3.1.5 (403).
# Anything missing: exit 1 saying what to set.
#
#   bash fabric-network/fabric-src.sh WORK
set -euo pipefail
FABRIC_VERSION=3.1.5
FABRIC_COMMIT=86c1172bec37e6590c6b1ae6f847833df48d65fc
FABRIC_SHA256=db44e2c416d261aa31d5156da3c5eef1698b615ab1f4b32baeccff23cf596aa9
# tree_sum of the tarball's fabric-3.1.5/ folder.
FABRIC_TREE_SHA256=d8ed4f75b911e32ea7caba5ac33b20efc4b05d0fd94b7b72ef2d58aacfbc792b
here=$(cd "$(dirname "$0")" && pwd)
name=fabric-$FABRIC_VERSION-src.tar.gz
url=${SKILLCHAIN_FABRIC_URL:-https://github.com/hyperledger/fabric/archive/$FABRIC_COMMIT.tar.gz}
fail() { printf 'fabric-src.sh: %s\n' "$*" >&2; exit 1; }
what_to_do="put the official source tarball ($name: git archive --prefix=fabric-$FABRIC_VERSION/ v$FABRIC_VERSION of github.com/hyperledger/fabric, commit $FABRIC_COMMIT, SHA-256 $FABRIC_SHA256) in a folder and set SKILLCHAIN_FABRIC_SRC to it (or FABRIC_SRC_TARBALL to the file)"
work=${1:?usage: fabric-src.sh WORK (an empty folder to unpack into)}

# The SHA-256 of a folder's files (path and content of each, in byte order) and links.
tree_sum() {
  (cd "$1" && { find . -type f -print0 | LC_ALL=C sort -z | xargs -0 sha256sum
    find . -type l -printf '%p -> %l\n' | LC_ALL=C sort; } | sha256sum | cut -c1-64)
}

if [ -n "${FABRIC_SRC_TARBALL:-}" ]; then
  tarball=$FABRIC_SRC_TARBALL
  [ -f "$tarball" ] || fail "FABRIC_SRC_TARBALL=$tarball is not a file: $what_to_do"
elif [ -n "${SKILLCHAIN_FABRIC_SRC:-}" ]; then
  tarball=$SKILLCHAIN_FABRIC_SRC/$name
  [ -f "$tarball" ] || fail "SKILLCHAIN_FABRIC_SRC=$SKILLCHAIN_FABRIC_SRC holds no $name: $what_to_do"
else
  tarball=$here/../../shared/fabric/$name
fi
if [ -f "$tarball" ]; then
  echo "$FABRIC_SHA256  $tarball" | sha256sum -c --quiet - >/dev/null 2>&1 ||
    fail "$tarball does not have the SHA-256 of the official v$FABRIC_VERSION source ($FABRIC_SHA256): $what_to_do"
  tar xzf "$tarball" -C "$work"
  echo "$work/fabric-$FABRIC_VERSION"
  exit 0
fi

command -v curl >/dev/null || fail "no Fabric source on this machine and no curl to download it: $what_to_do"
echo "downloading Fabric v$FABRIC_VERSION's source (commit ${FABRIC_COMMIT:0:12}) from $url" >&2
mkdir -p "$work/download"
curl -fsSL --retry 2 "$url" 2>"$work/curl.err" | tar xz -C "$work/download" 2>>"$work/curl.err" ||
  fail "cannot download $url ($(tail -n 1 "$work/curl.err")): $what_to_do"
top=$(find "$work/download" -mindepth 1 -maxdepth 1 -type d | head -n 1)
[ -n "$top" ] || fail "$url held no source folder: $what_to_do"
rm -rf "$top/docs" "$top/vagrant" "$top/images"
sum=$(tree_sum "$top")
[ "$sum" = "$FABRIC_TREE_SHA256" ] ||
  fail "the files of $url do not have the pinned tree SHA-256 ($FABRIC_TREE_SHA256, got $sum): nothing is built from them; $what_to_do"
mv "$top" "$work/fabric-$FABRIC_VERSION" && rm -rf "$work/download" "$work/curl.err"
echo "$work/fabric-$FABRIC_VERSION"
