#!/usr/bin/env bash
# The last step of a farm render: a contact sheet of the sequence and a summary of what was
# rendered (frames done, seconds per frame from each EXR's orbitrace:renderSeconds attribute,
# missing or unreadable frames). tools/farm/submit.sh submits it as a job that starts after every
# array task succeeded; it also runs by hand on any machine that sees the output folder:
#
#   tools/farm/summary.sh PATH.json 'OUT/frame_####.exr' [the render flags: --frames A-B[:S] ...]
#
# Writes OUT/contact_sheet.png and OUT/summary.txt (also printed). Exit 0 when every expected
# frame is there and readable, 1 otherwise, 2 for bad arguments. Needs ORBITRACE (default
# build/orbitrace) and iinfo (openimageio-tools).
#SBATCH --job-name=orbitrace-summary
#SBATCH --cpus-per-task=1
#SBATCH --output=orbitrace-summary-%j.log
set -euo pipefail
if [ $# -lt 2 ]; then
    echo "usage: summary.sh PATH OUT_PATTERN [render flags]" >&2
    exit 2
fi
campath=$1 pattern=$2
shift 2
orbitrace=${ORBITRACE:-build/orbitrace}
outdir=$(dirname -- "$pattern")

# The frame range: --frames/--frame among the render flags, else every frame of a JSON path.
range=""
while [ $# -gt 0 ]; do
    case $1 in
        --frames|--frame) range=${2:-}; shift ;;
        --frames=*|--frame=*) range=${1#*=} ;;
    esac
    shift
done
if [ -z "$range" ] && [ -f "$campath" ]; then
    n=$(sed -n 's/^[[:space:]]*"frames"[[:space:]]*:[[:space:]]*\([0-9][0-9]*\).*/\1/p' "$campath" | head -n1)
    [ -n "$n" ] && range="0-$((n - 1))"
fi
frames=()
if [[ $range =~ ^([0-9]+)-([0-9]+)(:([0-9]+))?$ ]]; then
    step=${BASH_REMATCH[4]:-1}
    for ((f = BASH_REMATCH[1]; f <= BASH_REMATCH[2]; f += step)); do frames+=("$f"); done
elif [[ $range =~ ^[0-9]+$ ]]; then
    frames=("$range")
fi

# Frame number -> file name, for #### (any run of #) and %0Nd patterns.
frame_file() {
    local name
    name=$(basename -- "$pattern")
    if [[ $name =~ ^(.*)%0?([0-9]*)d(.*)$ ]]; then
        printf "%s/%s%0${BASH_REMATCH[2]:-1}d%s" "$outdir" "${BASH_REMATCH[1]}" "$1" "${BASH_REMATCH[3]}"
    elif [[ $name =~ ^([^#]*)(#+)(.*)$ ]]; then
        printf "%s/%s%0${#BASH_REMATCH[2]}d%s" "$outdir" "${BASH_REMATCH[1]}" "$1" "${BASH_REMATCH[3]}"
    else
        echo "summary: $pattern has no frame field (#### or %04d)" >&2
        exit 2
    fi
}
if [ ${#frames[@]} -eq 0 ]; then  # unknown range (glTF animation path): whatever is there
    name=$(basename -- "$pattern")
    glob=$(sed -e 's/#\{1,\}/*/' -e 's/%0\{0,1\}[0-9]*d/*/' <<<"$name")
    for f in "$outdir"/$glob; do
        [ -e "$f" ] || continue
        num=$(iinfo -v "$f" 2>/dev/null | sed -n 's/^ *orbitrace:frame: *\([0-9]*\).*/\1/p')
        [ -n "$num" ] && frames+=("$num")
    done
    range="as found"
fi

table="" done=0 missing=() unreadable=()
for f in "${frames[@]}"; do
    file=$(frame_file "$f")
    if [ ! -e "$file" ]; then missing+=("$f"); continue; fi
    secs=$(iinfo -v "$file" 2>/dev/null | sed -n 's/^ *orbitrace:renderSeconds: *//p')
    if [ -z "$secs" ]; then unreadable+=("$f"); continue; fi
    done=$((done + 1))
    table+="$f $secs"$'\n'
done
stats=$(printf '%s' "$table" | awk 'NF == 2 { t += $2; if (n == 0 || $2 < mn) { mn = $2; fmn = $1 }
    if (n == 0 || $2 > mx) { mx = $2; fmx = $1 } n++ }
    END { if (n) printf "total %.3f s, mean %.3f s/frame, min %.3f s (frame %d), max %.3f s (frame %d)", t, t / n, mn, fmn, mx, fmx
          else printf "no frames" }')
temps=$(find "$outdir" -maxdepth 1 -name '.*.tmp-*' 2>/dev/null | wc -l)

sheet="$outdir/contact_sheet.png" sheet_status=written
if [ "$done" -eq 0 ] || ! "$orbitrace" preview "$pattern" --contact-sheet "$sheet" >"$outdir/.contact_sheet.log" 2>&1; then
    sheet_status="FAILED ($(tail -n1 "$outdir/.contact_sheet.log" 2>/dev/null || echo 'no frames'))"
fi
rm -f "$outdir/.contact_sheet.log"
failures=$(( ${#missing[@]} + ${#unreadable[@]} ))

{
    echo "orbitrace farm summary, $(date -u +%Y-%m-%dT%H:%M:%SZ)${SLURM_JOB_ID:+, job $SLURM_JOB_ID (after array ${FARM_ARRAY_JOB_ID:-?})}"
    echo "output:          $pattern"
    echo "frames done:     $done of ${#frames[@]} (${range:-?})"
    echo "render time:     $stats"
    echo "contact sheet:   $sheet: $sheet_status"
    echo "failures:        $failures"
    [ ${#missing[@]} -eq 0 ] || echo "missing frames:  ${missing[*]}"
    [ ${#unreadable[@]} -eq 0 ] || echo "unreadable:      ${unreadable[*]} (no orbitrace:renderSeconds; not an orbitrace EXR?)"
    [ "$temps" -eq 0 ] || echo "stray temporary files: $temps (from killed writers; --resume removes them)"
    echo "frame  renderSeconds"
    printf '%s' "$table" | awk 'NF == 2 { printf "%5d  %s\n", $1, $2 }'
} | tee "$outdir/summary.txt"
[ "$failures" -eq 0 ]
