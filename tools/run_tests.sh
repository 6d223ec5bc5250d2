#!/usr/bin/env bash
# Installs what is missing, builds orbitrace and runs every test. CI runs exactly this.
#   1. the unit tests of the libraries under AddressSanitizer + UndefinedBehaviorSanitizer,
#   2. the libFuzzer targets for 30 s each, EXR and golden manifest 15 s (ORBITRACE_FUZZ_SECONDS;
#      CI's whole run must stay well under 15 minutes on 2 cores (10.5 now): fuzz longer locally),
#   3. the whole suite on the Release build through ctest (labels unit, golden, farm).
# Arguments go to the final ctest, e.g. `bash tools/run_tests.sh -L unit`.
# ORBITRACE_QUICK=1 skips steps 1 and 2.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
jobs=$(nproc)

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"

if [ "${ORBITRACE_QUICK:-0}" != 1 ]; then
    echo "== unit tests under ASan + UBSan (clang, the fuzzers' tree)"
    asan_tests=(test_core test_camera test_scene test_accel test_imageio test_integrator)
    bash tools/sanitizer_build.sh "${asan_tests[@]}"
    # Each binary in two gtest shards, $jobs at a time: the integrator's tests dominate and
    # would otherwise run on one core. A failing shard's log is printed whole.
    # Third-party libraries (OpenImageIO's caches, TBB's pools) keep allocations until exit.
    mkdir -p build-fuzz/asan-logs
    # The Monte Carlo checks of the BSDFs' statistics (white furnaces, chi-square, directional
    # albedo) call the same code a million times, which every render test under ASan calls too:
    # they run in the Release suite (step 3) only. Under ASan they were half of this step.
    export GTEST_FILTER='-Bsdf.DirectionalAlbedoAgreesBetweenSamplingAndEvalAndNeverExceedsOne:Bsdf.SampledDirectionsFollowPdfByChiSquare:Layers.WhiteFurnaceNeverCreatesEnergyAndSamplingAgreesWithEval:Layers.SampledDirectionsFollowPdfByChiSquare:Iridescence.WhiteFurnaceNeverCreatesEnergy:Anisotropy.WhiteFurnaceNeverCreatesEnergy:Furnace.BoxSumsBouncesExactlyForEveryMaxDepth'
    for t in "${asan_tests[@]}"; do for s in 0 1; do echo "$t $s"; done; done |
        ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
        xargs -P "$jobs" -L 1 sh -c 'GTEST_TOTAL_SHARDS=2 GTEST_SHARD_INDEX=$1 "build-fuzz/tests/$0" --gtest_brief=1 \
            >"build-fuzz/asan-logs/$0.$1.log" 2>&1 && echo "$0 shard $1/2: $(grep -o "[0-9]* tests\? from.*ran.*" "build-fuzz/asan-logs/$0.$1.log" | tail -1)" ||
            { cat "build-fuzz/asan-logs/$0.$1.log"; echo "$0 shard $1/2 FAILED under ASan/UBSan"; exit 255; }'
    echo "== fuzzers"
    unset GTEST_FILTER
    bash tools/run_fuzzers.sh "${ORBITRACE_FUZZ_SECONDS:-30}"
fi

echo "== test suite (Release)"
ctest --test-dir build --output-on-failure -j"$jobs" "$@"
