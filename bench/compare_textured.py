#!/usr/bin/python3
"""orbitrace against Blender Cycles on the generated textured courtyard (issue 23's goals).

    /usr/bin/python3 bench/compare_textured.py [--scene bench/data/textured/textured.gltf]
        [--spp 32] [--width 320] [--height 240] [--runs 2] [--out DIR]

Make the scene first (bench/make_textured_scene.py). Needs build/orbitrace and Debian's blender
(bash tools/install_deps.sh --bench). Every render is its own process, both renderers 2 threads,
8 bounces, the same uniform sky (--env 0.6,0.7,0.8), the scene's glTF camera; runs interleave
(orbitrace, Cycles, orbitrace, ...) so a phase of the shared machine hits both. Measured per
renderer, the median over --runs:

  - load: orbitrace `info` (parse, decode every texture, build the emitters' tables; no BVH) as
    its own process; Cycles's import_s from render_cycles.py (the glTF importer; Cycles loads its
    images later, inside the render, so its figure is a lower bound of its load);
  - peak RSS of the whole rendering process (VmHWM, /usr/bin/time);
  - per-sample cost: the process at --spp N against the same process at 1 spp,
    (t_N - t_1) / (N - 1), both in CPU seconds (user + sys: what a shared machine does not
    inflate much) and wall seconds; the fixed cost of a process is t_1 less one sample;
  - variance per sample: two renders at N spp with seeds 0 and 1; the per-pixel variance of one
    render is (a - b)^2 / 2, as a relative figure (divided by m^2 + 0.01 with m = (a + b) / 2, the
    denoiser's relMSE normalisation), averaged over pixels, times N. With an unbiased renderer this
    is each renderer's error against its own converged image, with no reference render needed.

From those: time to equal noise, render-only = (Cycles's variance x its seconds per sample) /
(orbitrace's variance x its seconds per sample) — how many times faster orbitrace reaches any
noise level (goal >= 2); whole process at the noise of Cycles at --spp (goal >= 1.5): Cycles's
fixed cost + N samples against orbitrace's fixed cost + the samples it needs for that noise
(N x its variance / Cycles's). The two images' means are printed too: a renderer that is not
computing the same image is not compared fairly.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

import numpy as np
import OpenImageIO as oiio

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = "0.6,0.7,0.8"


def timed(cmd):
    """Runs cmd under /usr/bin/time -v; returns (cpu s, wall s, peak MB, stdout + stderr)."""
    p = subprocess.run(["/usr/bin/time", "-v"] + cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if p.returncode != 0:
        sys.exit("failed (%d): %s\n%s" % (p.returncode, " ".join(cmd), p.stdout[-3000:]))
    out = p.stdout

    def field(name):
        m = re.search(r"^\s*%s: (.+)$" % re.escape(name), out, re.M)
        return m.group(1).strip()
    user, sys_ = float(field("User time (seconds)")), float(field("System time (seconds)"))
    wall = field("Elapsed (wall clock) time (h:mm:ss or m:ss)").split(":")
    wall_s = sum(float(x) * 60 ** i for i, x in enumerate(reversed(wall)))
    return user + sys_, wall_s, int(field("Maximum resident set size (kbytes)")) / 1024.0, out


def orbitrace_cmd(a, out, spp, seed):
    return [os.path.join(ROOT, "build", "orbitrace"), "render", a.scene, "--allow-outside-uris", "--out", out,
            "--overwrite", "--float", "--width", str(a.width), "--height", str(a.height), "--spp", str(spp),
            "--seed", str(seed), "--env", ENV, "--max-depth", "8", "--threads", "2", "--progress", "none"]


def cycles_cmd(a, out, spp, seed):
    return ["blender", "-b", "--factory-startup", "-noaudio", "--python",
            os.path.join(ROOT, "bench", "cycles", "render_cycles.py"), "--", "--scene", a.scene, "--out", out,
            "--spp", str(spp), "--width", str(a.width), "--height", str(a.height), "--env", ENV,
            "--max-bounces", "8", "--threads", "2", "--seed", str(seed)]


def read_rgb(path):
    return oiio.ImageBuf(path).get_pixels(oiio.FLOAT)[..., :3].astype(np.float64)


def rel_variance_per_sample(a, b, spp):
    m = (a + b) / 2
    return float(np.mean((a - b) ** 2 / 2 / (m * m + 0.01))) * spp


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default=os.path.join(ROOT, "bench", "data", "textured", "textured.gltf"))
    ap.add_argument("--spp", type=int, default=32)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--out", default=None, help="keep the renders here (default: a temporary folder)")
    a = ap.parse_args()
    if not os.path.exists(a.scene):
        sys.exit("%s: not found; make it with bench/make_textured_scene.py" % a.scene)
    # Blender resolves the scene's relative URIs (../../samples/...) without following a linked
    # folder (bench/data/textured as a link), then renders the images it cannot find magenta;
    # orbitrace follows links. Both read the scene from its real place.
    a.scene = os.path.realpath(a.scene)
    out = a.out or tempfile.mkdtemp(prefix="orbitrace_textured_")
    os.makedirs(out, exist_ok=True)

    makers = {"orbitrace": orbitrace_cmd, "cycles": cycles_cmd}
    r = {k: {"load_cpu": [], "load_wall": [], "cpu1": [], "wall1": [], "cpuN": [], "wallN": [], "peak": []}
         for k in makers}
    for run in range(a.runs):
        for name, make in makers.items():
            if name == "orbitrace":
                cpu, wall, _, _ = timed([os.path.join(ROOT, "build", "orbitrace"), "info", a.scene, "--allow-outside-uris"])
                r[name]["load_cpu"].append(cpu)
                r[name]["load_wall"].append(wall)
            cpu, wall, _, log = timed(make(a, os.path.join(out, "%s_1.exr" % name), 1, 0))
            if name == "cycles":
                t = json.loads(re.search(r"^TIMING (\{.*\})$", log, re.M).group(1))
                r[name]["load_wall"].append(t["import_s"])
            r[name]["cpu1"].append(cpu)
            r[name]["wall1"].append(wall)
            cpu, wall, peak, _ = timed(make(a, os.path.join(out, "%s_s%d.exr" % (name, run % 2)), a.spp, run % 2))
            r[name]["cpuN"].append(cpu)
            r[name]["wallN"].append(wall)
            r[name]["peak"].append(peak)
            print("run %d %-9s 1 spp %.2f s CPU %.2f s wall; %d spp %.2f s CPU %.2f s wall, %.0f MB"
                  % (run + 1, name, r[name]["cpu1"][-1], r[name]["wall1"][-1], a.spp, cpu, wall, peak), flush=True)
    if a.runs < 2:  # the second seed
        for name, make in makers.items():
            timed(make(a, os.path.join(out, "%s_s1.exr" % name), a.spp, 1))

    # orbitrace's decoded-texture cache, warm: what a farm task or golden case pays after the first.
    cache = os.path.join(out, "texture_cache")
    warm_cmd = orbitrace_cmd(a, os.path.join(out, "orbitrace_warm.exr"), 1, 0) + ["--cache-dir", cache]
    timed(warm_cmd)  # fills the cache
    warm = [timed(warm_cmd) for _ in range(a.runs)]
    warm_cpu, warm_wall = statistics.median(w[0] for w in warm), statistics.median(w[1] for w in warm)
    warm_peak = statistics.median(w[2] for w in warm)

    med = {k: {f: statistics.median(v) for f, v in d.items() if v} for k, d in r.items()}
    res = {}
    for name in makers:
        m = med[name]
        s0, s1 = read_rgb(os.path.join(out, "%s_s0.exr" % name)), read_rgb(os.path.join(out, "%s_s1.exr" % name))
        per_cpu = (m["cpuN"] - m["cpu1"]) / (a.spp - 1)
        per_wall = (m["wallN"] - m["wall1"]) / (a.spp - 1)
        res[name] = dict(var=rel_variance_per_sample(s0, s1, a.spp), per_cpu=per_cpu, per_wall=per_wall,
                         fixed_cpu=m["cpu1"] - per_cpu, fixed_wall=m["wall1"] - per_wall, peak=m["peak"],
                         load_cpu=m.get("load_cpu"), load_wall=m["load_wall"], mean=((s0 + s1) / 2).mean(axis=(0, 1)))
    o, c = res["orbitrace"], res["cycles"]
    print("\n%dx%d, %d spp, --env %s, 2 threads, 8 bounces; medians of %d interleaved runs" % (a.width, a.height, a.spp, ENV, a.runs))
    print("| | orbitrace | Cycles | orbitrace / Cycles |\n|---|---|---|---|")
    print("| image mean R, G, B | %s | %s | %s |" % (" ".join("%.4f" % v for v in o["mean"]), " ".join("%.4f" % v for v in c["mean"]),
                                                    " ".join("%.3f" % v for v in o["mean"] / c["mean"])))
    print("| load, wall s (orbitrace `info`; Cycles glTF import, images not yet read) | %.2f | %.2f | %.2f |"
          % (o["load_wall"], c["load_wall"], o["load_wall"] / c["load_wall"]))
    print("| load, CPU s (orbitrace `info`) | %.2f | | |" % o["load_cpu"])
    print("| fixed cost of a process (start, load, BVH, write), CPU s / wall s | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f |"
          % (o["fixed_cpu"], o["fixed_wall"], c["fixed_cpu"], c["fixed_wall"], o["fixed_cpu"] / c["fixed_cpu"], o["fixed_wall"] / c["fixed_wall"]))
    print("| the same, warm texture cache (`--cache-dir`), CPU s / wall s | %.2f / %.2f | | %.2f / %.2f |"
          % (warm_cpu - o["per_cpu"], warm_wall - o["per_wall"], (warm_cpu - o["per_cpu"]) / c["fixed_cpu"],
             (warm_wall - o["per_wall"]) / c["fixed_wall"]))
    print("| peak RSS of the %d-spp render, MB | %.0f | %.0f | %.2f |" % (a.spp, o["peak"], c["peak"], o["peak"] / c["peak"]))
    print("| peak RSS of a 1-spp render, warm texture cache (mapped entries counted: page cache shared between processes), MB | %.0f | | %.2f |"
          % (warm_peak, warm_peak / c["peak"]))
    print("| CPU ms per sample (whole frame) | %.1f | %.1f | %.2f |" % (o["per_cpu"] * 1e3, c["per_cpu"] * 1e3, o["per_cpu"] / c["per_cpu"]))
    print("| wall ms per sample | %.1f | %.1f | %.2f |" % (o["per_wall"] * 1e3, c["per_wall"] * 1e3, o["per_wall"] / c["per_wall"]))
    print("| relative variance per sample | %.4g | %.4g | %.2f |" % (o["var"], c["var"], o["var"] / c["var"]))
    for unit, key in (("CPU", "per_cpu"), ("wall", "per_wall")):
        speed = (c["var"] * c[key]) / (o["var"] * o[key])
        n_o = a.spp * o["var"] / c["var"]
        fixed = "fixed_cpu" if unit == "CPU" else "fixed_wall"
        whole_c = c[fixed] + a.spp * c[key]
        whole_o = o[fixed] + n_o * o[key]
        print("| time to equal noise, render only, %s (Cycles / orbitrace; goal >= 2) | | | **%.2f** |" % (unit, speed))
        print("| whole process to Cycles's %d-spp noise, %s s (orbitrace needs %.1f spp; goal >= 1.5) | %.2f | %.2f | **%.2f** |"
              % (a.spp, unit, n_o, whole_o, whole_c, whole_c / whole_o))
    print("\nrenders in %s" % out)


if __name__ == "__main__":
    main()
