#!/usr/bin/env bash
# fabric-src.sh in a plain clone (a copy of the script with no ../shared beside it), no network:
# $SKILLCHAIN_FABRIC_SRC pointing at a temp copy of the tarball; a tarball with another
# checksum refused; the download route from a mirror archive laid out as GitHub's (another top
# folder, docs/ included) accepted by its files' checksum, and a tampered one refused;
# everything missing: a clear message and exit 1.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAILED: $*" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
name=fabric-3.1.5-src.tar.gz
tarball=${FABRIC_SRC_TARBALL:-${SKILLCHAIN_FABRIC_SRC:+$SKILLCHAIN_FABRIC_SRC/$name}}
tarball=${tarball:-$here/../../shared/fabric/$name}
[ -f "$tarball" ] || { echo "fabric-src-test: skipped, no $name on this machine (set SKILLCHAIN_FABRIC_SRC)"; exit 0; }
mkdir -p "$work/clone/fabric-network" "$work/copy"
cp "$here/fabric-src.sh" "$work/clone/fabric-network/"
cp "$tarball" "$work/copy/"
unpack() {
  local into=$work/into.$RANDOM; mkdir -p "$into"
  env -u FABRIC_SRC_TARBALL -u SKILLCHAIN_FABRIC_SRC "$@" bash "$work/clone/fabric-network/fabric-src.sh" "$into"
}

src=$(unpack SKILLCHAIN_FABRIC_SRC="$work/copy") || fail "SKILLCHAIN_FABRIC_SRC is not used"
grep -qx 'module github.com/hyperledger/fabric' "$src/go.mod" || fail "no Fabric source at $src"

mkdir -p "$work/bad" && head -c 4096 "$tarball" >"$work/bad/$name"
if err=$(unpack SKILLCHAIN_FABRIC_SRC="$work/bad" 2>&1); then fail "a tarball with another checksum was used: $err"; fi
grep -q "does not have the SHA-256 of the official v3.1.5 source" <<<"$err" || fail "unclear checksum refusal: $err"

if err=$(unpack SKILLCHAIN_FABRIC_URL="file://$work/nowhere.tar.gz" 2>&1); then fail "nothing to find, yet: $err"; fi
grep -q "cannot download file://$work/nowhere.tar.gz" <<<"$err" && grep -q "set SKILLCHAIN_FABRIC_SRC to it" <<<"$err" ||
  fail "the message for a machine without the source does not say what to set: $err"

# GitHub's archive of the commit: fabric-<commit>/, with the docs/ the tarball leaves out.
mkdir -p "$work/mirror"
mv "$src" "$work/mirror/fabric-86c1172bec37e6590c6b1ae6f847833df48d65fc"
mkdir -p "$work/mirror/fabric-86c1172bec37e6590c6b1ae6f847833df48d65fc/docs" && echo doc >"$work/mirror/fabric-86c1172bec37e6590c6b1ae6f847833df48d65fc/docs/index.md"
tar czf "$work/github.tar.gz" -C "$work/mirror" .
src=$(unpack SKILLCHAIN_FABRIC_URL="file://$work/github.tar.gz" 2>/dev/null) || fail "the download route refused a faithful archive"
grep -qx 'module github.com/hyperledger/fabric' "$src/go.mod" || fail "no Fabric source at $src"
echo "// tampered" >>"$work/mirror/fabric-86c1172bec37e6590c6b1ae6f847833df48d65fc/go.mod"
tar czf "$work/github.tar.gz" -C "$work/mirror" .
if err=$(unpack SKILLCHAIN_FABRIC_URL="file://$work/github.tar.gz" 2>&1); then fail "a tampered archive was used: $err"; fi
grep -q "do not have the pinned tree SHA-256" <<<"$err" || fail "unclear refusal of a tampered archive: $err"
echo "fabric-src-test: ok"
