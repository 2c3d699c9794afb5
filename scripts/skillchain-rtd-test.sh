#!/usr/bin/env bash
# scripts/skillchain-rtd.sh in a plain clone (a copy of the script with no ../shared beside it,
# HOME a temp folder), no network: SKILLCHAIN_RTD pointing at a temp copy of the benchmark;
# SKILLCHAIN_RTD_TASKS; the pinned download from a mirror folder, checked and cached; a mirror
# whose file has another checksum refused, nothing cached; everything missing: a clear message
# and exit 1.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAILED: $*" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
benchmark=$work/copy-of-rtd
mkdir -p "$work/clone/scripts" "$work/home" "$benchmark"
cp "$here/skillchain-rtd.sh" "$work/clone/scripts/"
# The benchmark's files, from wherever this machine has them.
cp "$(dirname "$(bash "$here/skillchain-rtd.sh")")"/{tasks.csv,PROMPT.txt,PROMPT_MALICIOUS.txt,models.txt} "$benchmark/"
resolve() { env -u SKILLCHAIN_RTD -u SKILLCHAIN_RTD_TASKS HOME="$work/home" "$@" bash "$work/clone/scripts/skillchain-rtd.sh"; }

[ "$(resolve SKILLCHAIN_RTD="$benchmark")" = "$benchmark/tasks.csv" ] || fail "SKILLCHAIN_RTD is not used"
[ "$(resolve SKILLCHAIN_RTD_TASKS="$benchmark/tasks.csv" SKILLCHAIN_RTD="$work")" = "$benchmark/tasks.csv" ] ||
  fail "SKILLCHAIN_RTD_TASKS does not come first"
if err=$(resolve SKILLCHAIN_RTD="$work/home" 2>&1); then fail "a folder without tasks.csv was accepted: $err"; fi
grep -q "SKILLCHAIN_RTD=$work/home holds no tasks.csv" <<<"$err" || fail "unclear refusal: $err"

if err=$(resolve SKILLCHAIN_RTD_URL="file://$work/nowhere" 2>&1); then fail "nothing to find, yet: $err"; fi
grep -q "cannot download file://$work/nowhere/tasks.csv" <<<"$err" && grep -q "set SKILLCHAIN_RTD to a folder" <<<"$err" ||
  fail "the message for a machine without the benchmark does not say what to set: $err"
[ ! -e "$work/home/.cache" ] || fail "a failed download left a cache"

cp -r "$benchmark" "$work/bad-mirror" && echo "tampered" >>"$work/bad-mirror/PROMPT.txt"
if err=$(resolve SKILLCHAIN_RTD_URL="file://$work/bad-mirror" 2>&1); then fail "a tampered file was accepted: $err"; fi
grep -q "PROMPT.txt does not have the pinned SHA-256" <<<"$err" || fail "unclear checksum refusal: $err"
[ ! -e "$work/home/.cache/skillchain/skillchain-rtd-e6597729cc3b" ] || fail "a tampered download was kept"

got=$(resolve SKILLCHAIN_RTD_URL="file://$benchmark" 2>/dev/null) || fail "the download from a good mirror failed"
[ "$got" = "$work/home/.cache/skillchain/skillchain-rtd-e6597729cc3b/tasks.csv" ] || fail "downloaded to $got"
cmp -s "$got" "$benchmark/tasks.csv" || fail "the cached tasks differ"
[ "$(resolve SKILLCHAIN_RTD_URL="file://$work/nowhere")" = "$got" ] || fail "the cached copy is not used again"
echo "skillchain-rtd-test: ok"
