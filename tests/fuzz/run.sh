#!/usr/bin/env bash
# A short fuzz run (CTest): run.sh FUZZER SECONDS CORPUS_DIR [DICTIONARY]
# Starts from the committed corpus (read only: new inputs go to a scratch folder) and fails on the
# first crash, sanitizer report, timeout (10 s an input) or memory blow-up (2 GiB); the input that
# did it is kept beside the scratch folder and named in the output.
set -euo pipefail
fuzzer=$1 seconds=$2 corpus=$3 dict=()
if [ -n "${4:-}" ] && [ -f "$4" ]; then dict=(-dict="$4"); fi
work=$(mktemp -d "${TMPDIR:-/tmp}/fg_fuzz_XXXXXX")
trap 'rm -rf "$work/new"; rmdir "$work" 2>/dev/null || true' EXIT
mkdir -p "$work/new"
"$fuzzer" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
  "${dict[@]}" -artifact_prefix="$work/" "$work/new" "$corpus"
