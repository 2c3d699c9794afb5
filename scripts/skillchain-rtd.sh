#!/usr/bin/env bash
# Prints the path of SkillChain-RTD's tasks.csv on this machine (PROMPT.txt, PROMPT_MALICIOUS.txt
# and models.txt lie beside it), so that a plain clone runs without its neighbours. The first of:
#   $SKILLCHAIN_RTD_TASKS   the tasks file itself
#   $SKILLCHAIN_RTD         a folder holding tasks.csv (when set, no other place is tried)
#   ../shared/skillchain-rtd/ beside the clone
#   ~/.cache/skillchain/skillchain-rtd-e6597729cc3b/, the pinned copy this script downloads
# else that copy is downloaded from the paper's public repository, github.com/farhadcuber/task-decomp
# at the pinned commit ($SKILLCHAIN_RTD_URL: a mirror of the same files), every file checked
# against its SHA-256 before the folder is kept. crates/rtd/src/lib.rs (the Rust programs and tests)
# looks in the same order; only this script downloads. Anything missing: exit 1 saying what to do.
#
#   bash scripts/skillchain-rtd.sh          e.g. TASKS=$(bash scripts/skillchain-rtd.sh)
set -euo pipefail
clone=$(cd "$(dirname "$0")/.." && pwd)
COMMIT=e6597729cc3b949b8feb3f06918b83f3bb26860e
cache=$HOME/.cache/skillchain/skillchain-rtd-${COMMIT:0:12}
url=${SKILLCHAIN_RTD_URL:-https://raw.githubusercontent.com/farhadcuber/task-decomp/$COMMIT}
# The pinned files and their SHA-256 (the same bytes as ../shared/skillchain-rtd/).
FILES="tasks.csv:70591e006afa6831277ef3269a7206280470c7fdb3fa80e319a435b366bb0d27
PROMPT.txt:7614c708a7d2763e632978b6b3fa6e718cf71664b01d7d9c50436179ffaf3a9d
PROMPT_MALICIOUS.txt:228ddd06db450ace5ef3483f9afd88d924b4ef203fa4a9040c39e195487c07c0
models.txt:af96b24565aed693015438de909c68fcac55c31d4bc472d3fda87bce100216c6"
fail() { printf 'skillchain-rtd.sh: %s\n' "$*" >&2; exit 1; }
what_to_do="set SKILLCHAIN_RTD to a folder holding a copy of github.com/farhadcuber/task-decomp (its tasks.csv, PROMPT.txt, PROMPT_MALICIOUS.txt, models.txt; commit ${COMMIT:0:12}), or SKILLCHAIN_RTD_TASKS to the tasks file"

if [ -n "${SKILLCHAIN_RTD_TASKS:-}" ]; then
  [ -f "$SKILLCHAIN_RTD_TASKS" ] || fail "SKILLCHAIN_RTD_TASKS=$SKILLCHAIN_RTD_TASKS is not a file: point it at SkillChain-RTD's tasks.csv, or unset it"
  echo "$SKILLCHAIN_RTD_TASKS"; exit 0
fi
if [ -n "${SKILLCHAIN_RTD:-}" ]; then
  [ -f "$SKILLCHAIN_RTD/tasks.csv" ] || fail "SKILLCHAIN_RTD=$SKILLCHAIN_RTD holds no tasks.csv: point it at a copy of github.com/farhadcuber/task-decomp, or unset it"
  echo "$SKILLCHAIN_RTD/tasks.csv"; exit 0
fi
for dir in "$clone/../shared/skillchain-rtd" "$cache"; do
  [ -f "$dir/tasks.csv" ] && { echo "$(cd "$dir" && pwd)/tasks.csv"; exit 0; }
done

command -v curl >/dev/null || fail "SkillChain-RTD is not on this machine and curl is missing to download it: install curl, or $what_to_do"
staging=$(mktemp -d "${TMPDIR:-/tmp}/skillchain-rtd.XXXXXX")
trap 'rm -rf "$staging"' EXIT
echo "downloading SkillChain-RTD (commit ${COMMIT:0:12}) from $url" >&2
while IFS=: read -r name sum; do
  curl -fsSL --retry 2 -o "$staging/$name" "$url/$name" 2>"$staging/curl.err" ||
    fail "cannot download $url/$name ($(tail -n 1 "$staging/curl.err")): on a machine without internet, $what_to_do"
  echo "$sum  $staging/$name" | sha256sum -c --quiet - >/dev/null 2>&1 ||
    fail "$url/$name does not have the pinned SHA-256 ($sum): nothing was kept; $what_to_do"
done <<<"$FILES"
rm -f "$staging/curl.err"
mkdir -p "$(dirname "$cache")"
rm -rf "$cache" && mv "$staging" "$cache" && trap - EXIT
echo "$cache/tasks.csv"
