#!/usr/bin/env python3
"""Turns build/orbitrace_bench's JSON (--benchmark_out) into the markdown tables of the README's
Performance section, with the machine at the top and every goal of issue 6 stated as met or not.

    python3 bench/results_table.py RESULTS.json [--load-before "1.0 0.9 0.8"] [--load-after ...]
        [--commit "$(git describe --always --dirty)"] [--cycles FILE] > table.md

Only reads the JSON (and, for the machine lines, lscpu, /proc, dpkg-query and git): no figure is
typed in here. Standard library only.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys

SCENES = ["cornell", "blog", "mesh10k", "mesh100k", "mesh1M", "inst10k", "inst100k", "inst1M", "textured"]
GOAL_RATIO = 0.6        # integrator rays/s / raw Embree rays/s
GOAL_GROWTH = 0.10      # the ratio may drop by at most 10 % from 10k to 1M triangles
GOAL_SCALING = 1.85     # 2 threads / 1 thread
GOAL_ANIMATION = 1.02   # N-frame sequence / N frames rendered alone


def run(cmd):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return ""


def machine_lines(context, load_before, load_after, commit):
    lscpu = {}
    for line in run(["lscpu"]).splitlines():
        key, _, value = line.partition(":")
        lscpu[key.strip()] = value.strip()
    mem_gib = 0.0
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    mem_gib = int(line.split()[1]) / 1024 / 1024
    except OSError:
        pass
    embree_pkg = run(["dpkg-query", "-W", "-f=${Version}", "libembree3-3"])
    build_type = "?"
    try:
        with open("build/CMakeCache.txt") as f:
            for line in f:
                if line.startswith("CMAKE_BUILD_TYPE:"):
                    build_type = line.split("=", 1)[1].strip()
    except OSError:
        pass
    commit = commit or run(["git", "describe", "--always", "--dirty"])
    cores = lscpu.get("Core(s) per socket", "?")
    sockets = lscpu.get("Socket(s)", "1")
    if not load_after:
        try:
            load_after = " ".join(open("/proc/loadavg").read().split()[:3])
        except OSError:
            load_after = "?"
    lines = [
        f"- CPU: {lscpu.get('Model name', '?')}, {lscpu.get('CPU(s)', '?')} logical CPUs "
        f"({cores} cores x {sockets} socket, {lscpu.get('Thread(s) per core', '?')} thread per core), "
        f"{mem_gib:.0f} GiB",
        f"- Embree {context.get('embree_version', '?')} (Debian package {embree_pkg or '?'}); orbitrace built "
        f"{build_type} (Debian's Google Benchmark library reports itself as a {context.get('library_build_type', '?')} "
        "build: that is its own bookkeeping, not the timed code)",
        f"- orbitrace {commit or '?'} ({'uncommitted changes in the tree' if commit.endswith('-dirty') else 'clean tree'}), "
        f"run {context.get('date', '?')}",
        f"- load average (1/5/15 min) before the run: {load_before or '?'}, after: {load_after}"
        " (the machine is shared; other work running at the same time lowers absolute figures and "
        "2-thread scaling most)",
    ]
    return lines


def si(x, unit=""):
    if x is None:
        return "–"
    for scale, suffix in ((1e9, " G"), (1e6, " M"), (1e3, " k")):
        if abs(x) >= scale:
            return f"{x / scale:.3g}{suffix}{unit}"
    return f"{x:.3g}{(' ' + unit) if unit else ''}"


def fmt(x, digits=3):
    """x to `digits` significant digits, never in exponent notation."""
    if x is None:
        return "–"
    if x <= 0:
        return f"{x:g}"
    decimals = max(0, digits - 1 - math.floor(math.log10(x)))
    return f"{x:.{decimals}f}"


def verdict(ok):
    return "**met**" if ok else "**not met**"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("json")
    ap.add_argument("--load-before", default="", help="/proc/loadavg's first 3 fields before the run")
    ap.add_argument("--load-after", default="", help="the same after the run (default: now)")
    ap.add_argument("--commit", default="", help="git describe --always --dirty at the run (default: now)")
    ap.add_argument("--cycles", help="output of bench/compare_cycles.sh to append")
    args = ap.parse_args()
    with open(args.json) as f:
        data = json.load(f)
    # Iteration runs by name; with --benchmark_repetitions every figure is the median of the
    # repetitions, and the goal figures show their range.
    reps = {}
    for b in data["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration" or b.get("error_occurred"):
            continue
        reps.setdefault(b.get("run_name", b["name"]), []).append(b)
    runs = {}
    for name, bs in reps.items():
        med = dict(bs[0])
        for key, value in bs[0].items():
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                med[key] = statistics.median(x[key] for x in bs)
        med["_reps"] = bs
        runs[name] = med

    def get(prefix):
        for name, b in runs.items():
            if name.startswith(prefix):
                return b
        return None

    def spread(b, key, digits=2):
        values = [x[key] for x in b["_reps"]]
        if len(values) < 2:
            return ""
        return f" ({min(values):.{digits}f}–{max(values):.{digits}f})"

    out = []
    p = out.append
    p("Machine:")
    p("")
    out.extend(machine_lines(data.get("context", {}), args.load_before, args.load_after, args.commit))
    p("")

    # Main table.
    table_start = len(out)
    p("| scene | frame | triangles | threads | s/frame | samples/s | closest rays/s | shadow rays/s | "
      "rays/s | raw Embree rays/s | ratio (goal ≥ 0.6) | BVH build s | peak MB (renderer's part) |")
    p("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    frame = {}
    problems = []
    for s in SCENES:
        build = get(f"Build/{s}/")
        for t in (1, 2):
            fr = get(f"Frame/{s}/threads:{t}/")
            mem = get(f"Memory/{s}/threads:{t}/")
            if not fr:
                continue
            frame[(s, t)] = fr
            for kind in ("camera", "closest", "shadow"):
                d = max((x.get(f"count_diff_{kind}", 0) for x in fr["_reps"]), key=abs)
                if d:
                    problems.append(f"{s}, {t} thread(s): RenderStats counted {int(d):+d} {kind} rays more than the ray log recorded")
            settings = f"{int(fr['width'])}×{int(fr['height'])}, {int(fr['spp'])} spp, depth {int(fr['max_depth'])}"
            peak = f"{mem['peak_mb']:.0f} (+{mem['renderer_mb']:.1f})" if mem else "–"
            ratio = fr["ratio"]
            p(f"| {s} | {settings} | {int(fr['triangles']):,} | {t} | {fmt(fr['s_per_frame'])} | {si(fr['samples_per_s'])} | "
              f"{si(fr['closest_rays_per_s'])} | {si(fr['shadow_rays_per_s'])} | {si(fr['rays_per_s'])} | "
              f"{si(fr['raw_rays_per_s'])} | {ratio:.2f}{spread(fr, 'ratio')}{'' if ratio >= GOAL_RATIO else ' ✗'} | "
              f"{fmt(build['build_s']) if build else '–'} | {peak} |")
    if not frame:
        del out[table_start:]
    p("")
    nrep = max((len(b["_reps"]) for b in runs.values()), default=1)
    p((f"Every figure is the median of {nrep} repetitions; ranges in brackets are the lowest and highest "
       "repetition. " if nrep > 1 else "") + "rays/s = closest-hit (camera rays included) + shadow rays the renderer counted, over its "
      "seconds per frame. Raw Embree = the same frame's rays, recorded through `RenderControl::ray_log` "
      "and replayed with nothing else in the loop (`rtcIntersect1` for camera and bounce rays, "
      "`rtcOccluded1` for shadow rays; 2 threads: `tbb::parallel_for` over the rays), alternating with "
      "the renders in the same benchmark, flush-to-zero on as in the renderer. The renderer traces camera rays as packets of 16 "
      "(`rtcIntersect16`), the raw replay one by one. BVH build s: Embree alone, on all cores. Peak MB: "
      "VmHWM of building the Renderer and rendering one frame, reset (`/proc/self/clear_refs`) just "
      "before the build; it includes the program and its mapped shared libraries (OpenImageIO's "
      "dependencies are most of it) and the loaded scene; in brackets what the Renderer and the frame "
      "added on top.")
    p("")

    # Goals.
    p("Goals:")
    p("")
    for t in (1, 2):
        rows = [(s, frame[(s, t)]["ratio"]) for s in SCENES if (s, t) in frame]
        if not rows:
            continue
        low = [f"{s} {r:.2f}" for s, r in rows if r < GOAL_RATIO]
        p(f"- Renderer / raw Embree ≥ {GOAL_RATIO}, {t} thread{'s' if t > 1 else ''}: "
          + (verdict(not low) + (": below on " + ", ".join(low) if low else f" on all {len(rows)} scenes")
             + f" (range {min(r for _, r in rows):.2f}–{max(r for _, r in rows):.2f})"))
    for kind in ("mesh", "inst"):
        for t in (1, 2):
            a, b = frame.get((f"{kind}10k", t)), frame.get((f"{kind}1M", t))
            if not a or not b:
                continue
            change = b["ratio"] / a["ratio"] - 1.0
            raw_change = b["raw_rays_per_s"] / a["raw_rays_per_s"] - 1.0
            raw = f"raw Embree throughput {raw_change:+.0%} over the same range"
            ca, cb = a.get("cores_used", t), b.get("cores_used", t)
            if abs(ca - cb) > 0.2:
                raw += f" (not comparable: the 10k renders got {ca:.2f} cores, the 1M renders {cb:.2f})"
            p(f"- Cost growth, {'one mesh' if kind == 'mesh' else '16 instances'}, {t} thread{'s' if t > 1 else ''}: "
              f"ratio {a['ratio']:.2f} at 10k → {b['ratio']:.2f} at 1M triangles ({change:+.0%}; goal: no drop of more "
              f"than 10 %) {verdict(change >= -GOAL_GROWTH)}; {raw}")
    # 2 threads / 1 thread: from Scaling/<scene>, which renders both in alternating pairs (side by
    # side); only when it did not run, from the separate Frame benchmarks' samples/s.
    scaling = []
    side_by_side = False
    for s in SCENES:
        sc = get(f"Scaling/{s}/")
        if sc:
            side_by_side = True
            rng = spread(sc, "scaling") + f" [{sc['cores_used']:.2f} cores"
            if "one_thread_core_spread" in sc:
                rng += f", 1-thread speed {sc['one_thread_core_spread']:.2f}× from core to core"
            rng += "]"
            scaling.append((s, sc["scaling"], rng, sc["cores_used"]))
            continue
        a, b = frame.get((s, 1)), frame.get((s, 2))
        if a and b:
            pairs = [y["samples_per_s"] / x["samples_per_s"] for x, y in zip(a["_reps"], b["_reps"])]
            rng = f" ({min(pairs):.2f}–{max(pairs):.2f})" if len(pairs) > 1 else ""
            if "cores_used" in b:
                rng += f" [{b['cores_used']:.2f} cores]"
            scaling.append((s, b["samples_per_s"] / a["samples_per_s"], rng, b.get("cores_used", 2.0)))
    if scaling:
        low = [s for s, x, _, _ in scaling if x < GOAL_SCALING]
        how = ("1- and 2-thread renders of the same frame in alternating pairs, the 1-thread ones pinned to "
               "each core in turn and averaged over the cores, `Scaling/<scene>`"
               if side_by_side else "samples/s of the separate Frame benchmarks")
        p(f"- 2 threads / 1 thread (samples/s) ≥ {GOAL_SCALING}, {how}: {verdict(not low)}"
          + (f" on {len(low)} of {len(scaling)} scenes" if low else "") + ": "
          + ", ".join(f"{s} {x:.2f}{r}" for s, x, r, _ in scaling)
          + " (in square brackets: CPU seconds per second of the 2-thread renders, i.e. how many cores "
          "they actually got, below 2 meaning other work shared the machine; and how much faster the fastest "
          "core rendered the frame with 1 thread than the slowest)")
        full = [(s, x) for s, x, _, c in scaling if c >= 1.9]
        if len(full) < len(scaling):
            full_low = [f"{s} {x:.2f}" for s, x in full if x < GOAL_SCALING]
            if full:
                p(f"  - counting only the {len(full)} scenes whose 2-thread renders got ≥ 1.9 cores: "
                  + verdict(not full_low) + (" (below: " + ", ".join(full_low) + ")" if full_low else ""))
            else:
                p("  - no 2-thread render got 1.9 cores or more, so this run cannot tell")
    anims = [b for n, b in runs.items() if n.startswith("Animation/")]
    for a in anims:
        p(f"- Animation overhead ≤ {GOAL_ANIMATION} ({int(a['frames'])} frames at {int(a['width'])}×{int(a['height'])}, "
          f"{int(a['spp'])} spp): {a['overhead']:.3f}{spread(a, 'overhead', 3)} {verdict(a['overhead'] <= GOAL_ANIMATION)}")
    if frame:
        p("- Ray counts: " + ("RenderStats and the recorded ray log agree on every scene (camera, closest, shadow)"
                              if not problems else "MISMATCH: " + "; ".join(problems)))
    p("")

    # Packets.
    pk = [(s, get(f"Packets/{s}/")) for s in SCENES]
    pk = [(s, b) for s, b in pk if b]
    if pk:
        p("Packets against single rays, on the recorded rays, 1 thread:")
        p("")
        p("| scene | camera rays, 1 per call (`rtcIntersect1`) | in packets of 16 (`rtcIntersect16`, coherent) | speed-up | "
          "bounce rays, 1 per call (`rtcIntersect1`) | in batches of 64 (`rtcIntersect1M`) | speed-up | "
          "shadow rays, 1 per call (`rtcOccluded1`) | in batches of 64 (`rtcOccluded1M`) | speed-up | same answers |")
        p("|---|---|---|---|---|---|---|---|---|---|---|")
        for s, b in pk:
            ok = b["hit_diff"] == 0 and b["blocked_diff"] == 0 and b.get("bounce_diff", 0) == 0
            same = "yes" if ok else (f"NO (camera hits {int(b['hit_diff']):+d}, bounce hits {int(b.get('bounce_diff', 0)):+d}, "
                                     f"occluded {int(b['blocked_diff']):+d})")
            p(f"| {s} | {si(b['camera_single_rays_per_s'])} | {si(b['camera_packet16_rays_per_s'])} | "
              f"{b['camera_packet_speedup']:.2f}× | {si(b['bounce_single_rays_per_s'])} | {si(b['bounce_1M_rays_per_s'])} | "
              f"{b['bounce_1M_speedup']:.2f}× | {si(b['shadow_single_rays_per_s'])} | {si(b['shadow_1M_rays_per_s'])} | "
              f"{b['shadow_1M_speedup']:.2f}× | {same} |")
        p("")
        p("Camera rays are grouped as the renderer groups them (each pixel's samples, in runs of up to 16), bounce and "
          "shadow rays in consecutive runs of 64 (the renderer makes one call per bounce for a pixel's group of up to 64 "
          "paths, so its batches are often smaller). The renderer uses all three batched forms.")
        p("")

    # Animation.
    if anims:
        p("Animation overhead: 8 frames of `camera_paths/blog_orbit_y.json` on `scenes/blog_scene.gltf`, all cores, "
          "as `orbitrace render --path` runs them (one Renderer built once; each frame rendered, then handed to the "
          "`FrameWriter` that runs `make_frame_exr` + `write_exr` — half, zip, atomic with fsync, into a temporary "
          "folder — in the background while the next frame renders), against the same 8 frames each rendered by "
          "`Renderer::render` alone; the two alternate.")
        p("")
        p("| frame | sequence s | frames alone s | overhead (goal ≤ 1.02) | of which: BVH build s | waiting for EXR writes s (all frames) | renders in the sequence / alone |")
        p("|---|---|---|---|---|---|---|")
        for a in anims:
            p(f"| {int(a['width'])}×{int(a['height'])}, {int(a['spp'])} spp | {a['sequence_s']:.3f} | {a['frames_alone_s']:.3f} | "
              f"{a['overhead']:.3f}{spread(a, 'overhead', 3)}{'' if a['overhead'] <= GOAL_ANIMATION else ' ✗'} | {a['build_s']:.4f} | {a['exr_s']:.4f} | "
              f"{a['render_overhead']:.3f} |")
        p("")

    if args.cycles and os.path.exists(args.cycles):
        p("Blender Cycles side by side (`bash bench/compare_cycles.sh`):")
        p("")
        p("```")
        p(open(args.cycles).read().rstrip())
        p("```")
        p("")
    sys.stdout.write("\n".join(out))


if __name__ == "__main__":
    main()
