#!/bin/sh
# ctest's fuzz run (label fuzz): run_fuzzer.sh <fuzzer> <seconds> <corpus> <work dir>
# Fuzzes for a bounded time (UNDERTOW_FUZZ_SECONDS overrides <seconds>),
# starting from the committed corpus; new inputs go to <work dir> (in the
# build tree, emptied first), never into the source tree. A crash, leak,
# timeout (5 s per input) or RSS above 1 GiB fails the test; libFuzzer writes
# the input to <work dir>/crash-* (add it to the corpus once fixed). The
# mutation seed is fixed (UNDERTOW_FUZZ_SEED, default 1) so that a CI run is
# reproducible; fuzz longer or with other seeds by hand.
set -eu
fuzzer=$1
seconds=${UNDERTOW_FUZZ_SECONDS:-$2}
corpus=$3
work=$4
rm -rf "$work"
mkdir -p "$work/new"
cd "$work"
exec "$fuzzer" -seed="${UNDERTOW_FUZZ_SEED:-1}" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=1024 -print_final_stats=1 \
  -artifact_prefix="$work/" new "$corpus"
