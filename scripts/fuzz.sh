#!/usr/bin/env bash
# Runs every libFuzzer target of a fuzz build (the fuzz preset) for SECONDS
# each, from a scratch copy of its committed seed corpus (fuzz/corpus/NAME;
# protobuf seeds are text, *.txtpb, encoded here with protoc), so that what a
# run adds stays in the build tree. Prints a table and writes a JSON report:
# executions, executions per second, new corpus entries and crashes per
# target. Exit status 1 when any target crashed (its input is in
# BUILD/fuzz-crashes/NAME/).
#   scripts/fuzz.sh BUILD_DIR SECONDS [TARGET...]
set -euo pipefail
build=$(realpath "$1")
seconds=$2
shift 2
src=$(cd "$(dirname "$0")/.." && pwd)
bin=$build/fuzz/bin
targets=("$@")
if ((${#targets[@]} == 0)); then
  for t in "$bin"/fuzz_*; do targets+=("$(basename "$t")"); done
fi
report=$build/fuzz-report.json
echo "[" >"$report"
first=1
failed=0
printf '%-22s %12s %10s %8s %8s\n' target executions exec/s corpus crashes
for t in "${targets[@]}"; do
  corpus=$build/fuzz-corpus/$t
  crashes=$build/fuzz-crashes/$t
  work=$build/fuzz-work/$t
  rm -rf "$corpus" "$crashes" "$work"
  mkdir -p "$corpus" "$crashes" "$work"
  for f in "$src"/fuzz/corpus/"$t"/*; do
    [[ -e $f ]] || continue
    if [[ $f == *.txtpb ]]; then
      protoc --encode=multiscope.v1.Envelope -I "$src/proto" "$src/proto/multiscope/v1/messages.proto" \
        <"$f" >"$corpus/$(basename "$f" .txtpb).pb"
    else
      cp "$f" "$corpus/"
    fi
  done
  seeds=$(find "$corpus" -type f | wc -l)
  log=$build/fuzz-work/$t.log
  # -timeout: an input that takes 10 s is a hang, reported like a crash.
  (cd "$work" && ASAN_OPTIONS=detect_leaks=1 "$bin/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$crashes/" "$corpus" >"$log" 2>&1) || true
  stat() { sed -n "s/^stat::$1: *//p" "$log" | tail -1; }
  execs=$(stat number_of_executed_units)
  rate=$(stat average_exec_per_sec)
  found=$(find "$crashes" -type f | wc -l)
  entries=$(($(find "$corpus" -type f | wc -l) - seeds))
  if [[ -z $execs ]]; then  # no final stats: the target died before libFuzzer could print them
    execs=0 rate=0
    ((found > 0)) || found=1
  fi
  ((found == 0)) || failed=1
  printf '%-22s %12s %10s %8s %8s\n' "$t" "$execs" "$rate" "$entries" "$found"
  ((first)) || echo "," >>"$report"
  first=0
  printf '  {"target": "%s", "seconds": %s, "executions": %s, "exec_per_s": %s, "new_corpus_entries": %s, "crashes": %s}' \
    "$t" "$seconds" "$execs" "$rate" "$entries" "$found" >>"$report"
  if ((found > 0)); then
    echo "  $t: crashed; inputs in $crashes, log $log:"
    grep -m3 -E "ERROR: |runtime error:|terminate called|INTERNAL reply|deadly signal" "$log" | sed 's/^/    /' || true
  fi
done
printf '\n]\n' >>"$report"
echo "fuzz: report in $report"
exit $failed
