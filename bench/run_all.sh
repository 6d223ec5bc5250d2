#!/usr/bin/env bash
# Everything issue 6 asks bench/ to measure, in one command:
#   bash bench/run_all.sh [--cycles] [--min-time S] [--repetitions N] [--filter RE] [--out DIR]
# Builds build/orbitrace_bench if needed (configuring build/ as Release if it does not exist),
# runs it once with JSON output, then prints the markdown tables (machine, per-scene table, goals,
# packets, animation overhead) and writes them to bench/results/latest.md, the raw JSON to
# bench/results/latest.json. About 4 minutes on the 2-core machine of the README.
#   --cycles (or ORBITRACE_BENCH_CYCLES=1)  also runs bench/compare_cycles.sh (Blender Cycles side
#                  by side, ORBITRACE_BENCH_CYCLES_RUNS=3 interleaved runs, a few minutes more) when
#                  blender is installed (bash tools/install_deps.sh --bench); not needed otherwise
#   --min-time S   Google Benchmark's minimum time per benchmark and repetition (default 0.5)
#   --repetitions N  repetitions of every benchmark (default 3); the table shows medians and ranges
#                    (--min-time 0.1 --repetitions 1 for a quick look, about a minute)
#   --filter RE    only the benchmarks matching RE (the table shows what ran)
#   --out DIR      write latest.md / latest.json there instead of bench/results
#   --denoise      also runs build/orbitrace_denoise_bench (the denoiser's relMSE table and ms per
#                  megapixel, issue 17) and appends its table; its 4096-spp references are made once
#                  into bench/refs/ (gitignored), several minutes the first time
set -euo pipefail
cd "$(dirname "$0")/.."
cycles=${ORBITRACE_BENCH_CYCLES:-0}
denoise=0
min_time=0.5
repetitions=3
filter=.
out=bench/results
while [ $# -gt 0 ]; do
    case $1 in
        --cycles) cycles=1 ;;
        --denoise) denoise=1 ;;
        --min-time) min_time=$2; shift ;;
        --repetitions) repetitions=$2; shift ;;
        --filter) filter=$2; shift ;;
        --out) out=$2; shift ;;
        -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
        *) echo "run_all.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
    shift
done

[ -f build/build.ninja ] || [ -f build/Makefile ] || cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
targets=(--target orbitrace_bench)
[ "$cycles" = 1 ] && targets+=(--target orbitrace)
[ "$denoise" = 1 ] && targets+=(--target orbitrace_denoise_bench)
cmake --build build -j2 "${targets[@]}"

mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
commit=$(git describe --always --dirty 2>/dev/null || echo unknown)
start=$(date +%s)
build/orbitrace_bench --benchmark_filter="$filter" --benchmark_min_time="$min_time" \
    --benchmark_repetitions="$repetitions" --benchmark_display_aggregates_only=true \
    --benchmark_out="$tmp/results.json" --benchmark_out_format=json
load_after=$(cut -d' ' -f1-3 /proc/loadavg)
echo "orbitrace_bench: $(( $(date +%s) - start )) s" >&2

cycles_args=()
if [ "$cycles" = 1 ]; then
    if command -v blender >/dev/null; then
        if bash bench/compare_cycles.sh "${ORBITRACE_BENCH_CYCLES_RUNS:-3}" | tee "$tmp/cycles.txt"; then
            cycles_args=(--cycles "$tmp/cycles.txt")
        else
            echo "run_all.sh: bench/compare_cycles.sh failed; the table goes without it" >&2
        fi
    else
        echo "run_all.sh: --cycles: blender is not installed (bash tools/install_deps.sh --bench); skipped" >&2
    fi
fi

python3 bench/results_table.py "$tmp/results.json" --load-before "$load_before" --load-after "$load_after" \
    --commit "$commit" "${cycles_args[@]}" >"$tmp/latest.md"
if [ "$denoise" = 1 ]; then
    { echo; echo "### Denoiser (build/orbitrace_denoise_bench)"; echo; build/orbitrace_denoise_bench; } >>"$tmp/latest.md"
fi
cp "$tmp/results.json" "$out/latest.json"
cp "$tmp/latest.md" "$out/latest.md"
echo
cat "$out/latest.md"
echo
echo "written: $out/latest.md, $out/latest.json" >&2
