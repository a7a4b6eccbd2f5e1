#!/usr/bin/env bash
# Fuzzes the settings loaders with libFuzzer (docs/testing.md, "Fuzzing"): configures a clang build in build-fuzz/
# (HELITRACK_FUZZ=ON: libFuzzer coverage, AddressSanitizer, UndefinedBehaviorSanitizer, assertions on), builds the
# target, and fuzzes each loader for SECONDS (default 60) on a corpus of its own seeded from config/ and
# tests/fuzz/seeds/. The property (tests/fuzz/fuzz_config.cpp): any input loads or raises io::ConfigError.
#
#   tests/fuzz/run_fuzz.sh [SECONDS] [TARGET ...]     TARGET: scenario vehicle controller set path_csv
#                                                     (default: every one this build has)
#
# A crash leaves its input in build-fuzz/fuzz-artifacts/TARGET/ and the script fails; reproduce it with
#   HELITRACK_FUZZ_TARGET=TARGET build-fuzz/bin/helitrack_fuzz_config build-fuzz/fuzz-artifacts/TARGET/crash-...
# Without clang++ and libFuzzer (Debian: clang-14, libfuzzer-14-dev, libclang-rt-14-dev; scripts/install-deps.sh
# installs them) the run is skipped with a message, or fails with FUZZ_REQUIRE=1 (CI: `make fuzz`).
set -euo pipefail
seconds=${1:-60}
shift || true
cd "$(dirname "$0")/../.."
build=${FUZZ_BUILD_DIR:-build-fuzz}
require=${FUZZ_REQUIRE:-0}

unavailable() {
  if [[ "$require" == 1 ]]; then
    echo "run_fuzz.sh: $1 (FUZZ_REQUIRE=1: failing)" >&2
    exit 1
  fi
  echo "run_fuzz.sh: $1; fuzzing skipped"
  exit 0
}

compiler=""
for c in clang++-14 clang++; do
  if command -v "$c" > /dev/null; then compiler=$(command -v "$c"); break; fi
done
[[ -n "$compiler" ]] || unavailable "no clang++ found (Debian: apt-get install clang-14 libfuzzer-14-dev)"
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
printf 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n' > "$probe/p.cpp"
if ! "$compiler" -fsanitize=fuzzer,address,undefined "$probe/p.cpp" -o "$probe/p" 2> "$probe/err"; then
  unavailable "$compiler cannot link libFuzzer with the sanitizers (Debian: apt-get install libfuzzer-14-dev \
libclang-rt-14-dev): $(head -c 300 "$probe/err")"
fi

launcher=()
if command -v ccache > /dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
# -O1 -g1 as in the sanitizer build (Makefile): quicker to build than -O2 -g, stack traces with file:line, and
# without NDEBUG, so that Eigen's index and size assertions are checked too.
cmake -S . -B "$build" -G Ninja -DCMAKE_CXX_COMPILER="$compiler" -DCMAKE_BUILD_TYPE=Fuzz -DCMAKE_CXX_FLAGS_FUZZ="-O1 -g1" \
  -DHELITRACK_FUZZ=ON -DHELITRACK_BUILD_TESTS=OFF -DHELITRACK_BUILD_BENCH=OFF -DHELITRACK_PYTHON=OFF \
  -DHELITRACK_WITH_MPI=OFF "${launcher[@]}" > /dev/null
cmake --build "$build" --target helitrack_fuzz_config -j "${JOBS:-2}"
fuzzer="$build/bin/helitrack_fuzz_config"

targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
  targets=(scenario vehicle controller set)
  if [[ -f include/helitrack/io/path_csv.hpp ]]; then targets+=(path_csv); fi
fi

seeds="$build/fuzz-seeds"
rm -rf "$seeds"
mkdir -p "$seeds"
# Every settings file and path file under config/, and the inputs kept in tests/fuzz/seeds/ (among them every input
# that once crashed a loader): each target starts from all of them.
find config -type f \( -name '*.yaml' -o -name '*.csv' \) | while read -r f; do cp "$f" "$seeds/$(echo "$f" | tr / _)"; done
find tests/fuzz/seeds -type f -exec cp {} "$seeds/" \; 2> /dev/null || true

status=0
summary=()
for target in "${targets[@]}"; do
  corpus="$build/fuzz-corpus/$target"
  artifacts="$build/fuzz-artifacts/$target"
  log="$build/fuzz-$target.log"
  mkdir -p "$corpus" "$artifacts"
  echo "run_fuzz.sh: fuzzing '$target' for $seconds s (log: $log)"
  # -timeout: one input taking longer than 10 s is a hang (the work limits bound everything the loaders do).
  # -len_control=0: long inputs from the start (settings files of a few kB are the seeds).
  rc=0
  # The target's copy of config/ goes under TMPDIR: a crash (which skips its clean-up) leaves it here, not in /tmp.
  mkdir -p "$build/fuzz-tmp"
  TMPDIR="$build/fuzz-tmp" HELITRACK_FUZZ_TARGET=$target "$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len=16384 -len_control=0 -print_final_stats=1 -dict=tests/fuzz/settings.dict \
    -artifact_prefix="$artifacts/" "$corpus" "$seeds" > "$log" 2>&1 || rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rm -rf "$build/fuzz-tmp"
  units=$(ls "$corpus" | wc -l)
  if [[ $rc -ne 0 ]]; then
    status=1
    tail -40 "$log"
    summary+=("$target: FAILED (exit $rc) after ${runs:-?} executions; input in $artifacts/")
  else
    summary+=("$target: ${runs:-?} executions in $seconds s, corpus $units inputs, no crash")
  fi
done
printf 'run_fuzz.sh: %s\n' "${summary[@]}"
exit $status
