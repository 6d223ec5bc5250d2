#!/usr/bin/env bash
# Side-by-side speed and accuracy of orbitrace and Blender Cycles on the Cornell box, interleaved
# runs in one invocation (ratios are the figures that count; absolute seconds are context): the
# time ratio at equal spp, RMSE against the reference at equal spp, and RMSE at equal time.
#   bash bench/compare_cycles.sh [runs=3]
# Needs Debian's blender (bash tools/install_deps.sh --bench). The Cycles scripts are in bench/cycles/,
# the reference render in bench/data/ (its README says how it was made).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
cycles_py=bench/cycles/render_cycles.py
ref=bench/data/reference_cornell_128_4096spp.exr
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
[ -x build/orbitrace ] || { echo "build orbitrace first (bash tools/run_tests.sh or cmake --build build)"; exit 2; }
command -v blender >/dev/null || { echo "blender is not installed: apt-get install -y blender"; exit 2; }

orbitrace_time() {  # width height spp file -> "seconds rays_per_s"
    build/orbitrace render scenes/cornell_box.gltf --out "$4" --width "$1" --height "$2" --spp "$3" \
        --max-depth 8 --threads 2 --float --overwrite 2>&1 |
        sed -n 's/^frame 0 (1\/1): \([0-9.]*\) s, \([0-9.]*\) Mrays\/s.*/\1 \2/p'
}
cycles_time() {  # width height spp file -> seconds (render only)
    blender -b --factory-startup -noaudio --python "$cycles_py" -- --scene scenes/cornell_box.gltf \
        --out "$4" --spp "$3" --width "$1" --height "$2" --max-bounces 8 --threads 2 \
        --material-mode lambert 2>&1 | sed -n 's/^TIMING .*"render_s": \([0-9.]*\).*/\1/p'
}
rmse() { /usr/bin/python3 bench/cycles/compare_exr.py "$1" "$ref" | awk '$1 == "rmse" {print $2}'; }

echo "Cornell box 256x256, 64 spp, max bounces 8, 2 threads; $runs interleaved runs"
o_all=() c_all=()
for i in $(seq "$runs"); do
    read -r o_s o_rays < <(orbitrace_time 256 256 64 "$out/o.exr")
    c_s=$(cycles_time 256 256 64 "$out/c.exr")
    echo "run $i: orbitrace $o_s s ($o_rays Mrays/s)   cycles $c_s s   ratio $(echo "$c_s / $o_s" | bc -l | cut -c1-5)"
    o_all+=("$o_s"); c_all+=("$c_s")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
o_med=$(median "${o_all[@]}"); c_med=$(median "${c_all[@]}")
echo "median: orbitrace $o_med s, cycles $c_med s, cycles/orbitrace = $(echo "$c_med / $o_med" | bc -l | cut -c1-5)"

echo "RMSE against the 4096-spp Cycles reference, 128x128, 64 spp:"
read -r o128_s _ < <(orbitrace_time 128 128 64 "$out/o128.exr")
c128_s=$(cycles_time 128 128 64 "$out/c128.exr")
echo "  orbitrace $(rmse "$out/o128.exr") ($o128_s s)   cycles $(rmse "$out/c128.exr") ($c128_s s)"
# Equal time: as many samples as orbitrace renders in Cycles's 64-spp time at 128x128 (the time
# ratio measured just above, rounded down), then its RMSE; Cycles's 64-spp RMSE is the comparison.
eq_spp=$(echo "64 * $c128_s / $o128_s" | bc -l | cut -d. -f1)
[ "${eq_spp:-0}" -ge 64 ] || eq_spp=64
read -r oeq_s _ < <(orbitrace_time 128 128 "$eq_spp" "$out/oeq.exr")
echo "RMSE at equal time (128x128): orbitrace $eq_spp spp in $oeq_s s: $(rmse "$out/oeq.exr")   cycles 64 spp in $c128_s s: $(rmse "$out/c128.exr")"
