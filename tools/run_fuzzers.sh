#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for a bounded time
# (default 60 s; the EXR reader and the golden manifest parser half of it) on seed corpora made from the shipped scenes and paths, the fuzz regressions and
# the third-party models of tests/data/models, with the dictionaries of glTF and camera-path
# tokens in fuzz/.
# Exits non-zero on any finding; the crashing input is left in build-fuzz/findings/.
# The mutation seed is fixed (ORBITRACE_FUZZ_SEED, default 1) so a CI run explores the same inputs
# as a local one of the same length; set it to 0 for a fresh random seed when hunting bugs.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
bash tools/sanitizer_build.sh fuzz_camera_path fuzz_gltf fuzz_exr fuzz_golden_manifest
rm -rf build-fuzz/corpus build-fuzz/findings
mkdir -p build-fuzz/corpus/camera_path build-fuzz/corpus/gltf build-fuzz/corpus/exr build-fuzz/corpus/golden_manifest build-fuzz/findings
cp camera_paths/*.json build-fuzz/corpus/camera_path/
for f in camera_paths/any_model/*.json; do cp "$f" "build-fuzz/corpus/camera_path/any_model_$(basename "$f")"; done
cp scenes/test/plane_*.gltf scenes/cornell_box.gltf scenes/furnace_box.gltf build-fuzz/corpus/gltf/
cp tests/fuzz_regressions/*.gltf build-fuzz/corpus/gltf/
find tests/data/models -name '*.gltf' -size -200k -exec cp {} build-fuzz/corpus/gltf/ \;
# Frames as orbitrace writes them (the golden references, the Cycles references) and a manifest.
find tests/golden tests/data -name '*.exr' -size -64k -exec cp {} build-fuzz/corpus/exr/ \;
cp tests/golden/golden.json build-fuzz/corpus/golden_manifest/
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/fuzz/lsan.supp  # third-party leaks, by function name
# The two parsers of files from strangers get the full time; the EXR reader and the manifest
# parser half of it each. Each fuzzer is one process on one core, so they run $(nproc) at a time
# (the two long ones together, then the two short ones): the same inputs, half the wall time.
fuzz_one() {
    local target=$1 t=$seconds
    case $target in exr|golden_manifest) t=$(( (seconds + 1) / 2 )) ;; esac
    local dict=()
    [ -f "fuzz/$target.dict" ] && dict=(-dict="fuzz/$target.dict")
    build-fuzz/fuzz/fuzz_$target build-fuzz/corpus/$target -max_total_time="$t" -max_len=65536 \
        "${dict[@]}" -seed="${ORBITRACE_FUZZ_SEED:-1}" -timeout=10 -rss_limit_mb=4096 -artifact_prefix=build-fuzz/findings/$target- -print_final_stats=1 \
        2>build-fuzz/fuzz_$target.log || { tail -40 build-fuzz/fuzz_$target.log; echo "fuzz_$target found a bug: build-fuzz/findings/"; return 1; }
    echo "fuzz_$target: ${t} s, $(grep -E "stat::number_of_executed_units|stat::peak_rss_mb" build-fuzz/fuzz_$target.log | tr -s ' ' | tr '\n' ' ')"
}
export -f fuzz_one
export seconds
printf '%s\n' camera_path gltf exr golden_manifest | xargs -P "$(nproc)" -I{} bash -c 'fuzz_one {}'
