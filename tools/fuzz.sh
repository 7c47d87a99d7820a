#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, the `fuzz` preset: Clang 14, ASan + UBSan, build/fuzz) and
# runs each for a bounded time, starting from its seed corpus in fuzz/corpus/<name>.
#   tools/fuzz.sh [SECONDS] [NAME[=SECONDS]...]   SECONDS per target (default 10; NAME=SECONDS for
#                                                 one target); NAMEs: netft_rdt, cycle...
# New inputs go to build/fuzz/corpus/<name> (kept between runs), crashes to
# build/fuzz/artifacts/<name>-crash-*; reproduce one with build/fuzz/fuzz/forcesense_fuzz_<name> FILE.
# Exits non-zero when a target finds a crash, a hang (over 10 s on one input) or a leak.
# FUZZ_JOBS sets the build's parallel jobs and how many targets run at once (default 2); FUZZ_SEED
# fixes libFuzzer's seed (CI).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-10}
shift || true
all=(netft_rdt netft_xml rrc_line bh8_reply can_frame calibration fitting payload cycle)
names=("$@")
[ ${#names[@]} -gt 0 ] || names=("${all[@]}")

build=build/fuzz
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
t0=$(date +%s)
cmake --preset fuzz "${launcher[@]}" >/dev/null
# CMake's Makefiles build the goals of one `--target a b c` call one after another, and a target
# of one source file keeps one job busy; so when every target is asked for, build the aggregate
# `fuzzers` instead, whose parts make runs side by side.
targets=()
for n in "${names[@]}"; do
  [[ " ${targets[*]} " == *" forcesense_fuzz_${n%%=*} "* ]] || targets+=("forcesense_fuzz_${n%%=*}")
done
every=1
for n in "${all[@]}"; do [[ " ${targets[*]} " == *" forcesense_fuzz_$n "* ]] || every=0; done
[ "$every" -eq 1 ] && targets=(fuzzers)
cmake --build "$build" -j "${FUZZ_JOBS:-2}" --target "${targets[@]}"
echo "fuzz: built ${#names[@]} target(s) in $(( $(date +%s) - t0 )) s"

# One target per job at a time (FUZZ_JOBS), each to its own log; results in the order named.
run_one() {
  local n=${1%%=*} secs=$seconds
  [[ $1 == *=* ]] && secs=${1#*=}
  local work="$build/corpus/$n" log="$build/fuzz_$n.log" rc=0 runs
  mkdir -p "$work" "$build/artifacts"
  "$build/fuzz/forcesense_fuzz_$n" "$work" "fuzz/corpus/$n" -max_total_time="$secs" \
    -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 ${FUZZ_SEED:+-seed="$FUZZ_SEED"} \
    -artifact_prefix="$build/artifacts/$n-" >"$log" 2>&1 || rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  if [ "$rc" -ne 0 ]; then
    echo "fuzz: $n FAILED after ${runs:-?} inputs (exit $rc); log $log:"
    grep -E 'fuzz check failed|ERROR|SUMMARY|Test unit written' "$log" || tail -20 "$log"
  else
    echo "fuzz: $n ok, ${runs:-?} inputs in $secs s, corpus $(ls "$work" | wc -l) files"
  fi
  return "$rc"
}
pids=()
for n in "${names[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "${FUZZ_JOBS:-2}" ]; do wait -n || true; done
  run_one "$n" >"$build/fuzz_${n%%=*}.result" &
  pids+=($!)
done
failed=0
for i in "${!names[@]}"; do
  wait "${pids[$i]}" || failed=1
  cat "$build/fuzz_${names[$i]%%=*}.result"
done
echo "fuzz: done in $(( $(date +%s) - t0 )) s"
exit "$failed"
