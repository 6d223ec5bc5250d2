#!/usr/bin/python3
"""--light-sampler tree against --light-sampler power: noise per sample and time per sample.

    /usr/bin/python3 bench/compare_light_samplers.py SCENE.gltf [--spp 32] [--width 320]
        [--height 240] [--runs 2] [--env R,G,B] [--threads 2] [ORBITRACE RENDER FLAGS...]

Every render is its own process of build/orbitrace (after an untimed warm-up render of each, so
that the page cache and a --cache-dir are warm); the two samplers' runs interleave (tree,
power, tree, ...) so a phase of a shared machine hits both. Per sampler, the median over --runs:

  - time per sample: the process at --spp N against the same process at 1 spp, (t_N - t_1) /
    (N - 1), in CPU seconds (user + sys) and wall seconds;
  - variance per sample: two renders at N spp with seeds 0 and 1; the per-pixel variance of one
    render is (a - b)^2 / 2, relative (over m^2 + 0.01, m = (a + b) / 2), averaged over pixels,
    times N (docs/performance.md's measure: for an unbiased renderer, the error against its own
    converged image, without a converged render);
  - the image mean (the two samplers must compute the same image).

The least process CPU times over the runs give a second per-sample cost, the one to read on a
loaded machine. Then efficiency: time to equal noise = (power's variance x its CPU per sample) / (tree's ...):
how many times sooner the tree reaches any noise level (> 1: the tree is better).
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile

import numpy as np
import OpenImageIO as oiio

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def timed(cmd):
    """Runs cmd under /usr/bin/time -v; returns (cpu s, wall s)."""
    p = subprocess.run(["/usr/bin/time", "-v"] + cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if p.returncode != 0:
        sys.exit("failed (%d): %s\n%s" % (p.returncode, " ".join(cmd), p.stdout[-3000:]))

    def field(name):
        return re.search(r"^\s*%s: (.+)$" % re.escape(name), p.stdout, re.M).group(1).strip()
    cpu = float(field("User time (seconds)")) + float(field("System time (seconds)"))
    wall = field("Elapsed (wall clock) time (h:mm:ss or m:ss)").split(":")
    return cpu, sum(float(x) * 60 ** i for i, x in enumerate(reversed(wall)))


def read_rgb(path):
    return oiio.ImageBuf(path).get_pixels(oiio.FLOAT)[:, :, :3].astype(np.float64)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, default=32)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--env", default="")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="")
    ap.add_argument("--exe", default=os.path.join(ROOT, "build", "orbitrace"))
    a, extra = ap.parse_known_args()  # other flags go to every orbitrace render
    out = a.out or tempfile.mkdtemp(prefix="lightsampler-")
    exe = a.exe

    def cmd(sampler, spp, seed, name):
        c = [exe, "render", a.scene, "--out", os.path.join(out, name), "--spp", str(spp), "--width", str(a.width),
             "--height", str(a.height), "--seed", str(seed), "--threads", str(a.threads), "--float", "--overwrite", "-q",
             "--light-sampler", sampler]
        return c + (["--env", a.env] if a.env else []) + extra

    samplers = ["tree", "power"]
    res = {s: {"cpu": [], "wall": [], "var": [], "mean": [], "t1": [], "tn": []} for s in samplers}
    for s in samplers:  # warm-up (page cache, a --cache-dir's entries), not timed
        timed(cmd(s, 1, 0, "warm.exr"))
    for run in range(a.runs):
        for s in samplers:
            t1 = timed(cmd(s, 1, 0, "%s_1.exr" % s))
            tn = timed(cmd(s, a.spp, 0, "%s_a.exr" % s))
            timed(cmd(s, a.spp, 1, "%s_b.exr" % s))
            x, y = read_rgb(os.path.join(out, "%s_a.exr" % s)), read_rgb(os.path.join(out, "%s_b.exr" % s))
            m = 0.5 * (x + y)
            var = float(np.mean((x - y) ** 2 / 2.0 / (m * m + 0.01))) * a.spp
            r = res[s]
            r["t1"].append(t1[0])
            r["tn"].append(tn[0])
            r["cpu"].append((tn[0] - t1[0]) / (a.spp - 1))
            r["wall"].append((tn[1] - t1[1]) / (a.spp - 1))
            r["var"].append(var)
            r["mean"].append(m.reshape(-1, 3).mean(axis=0))
            print("run %d %-5s cpu/sample %.4f s wall/sample %.4f s rel. variance/sample %.4f" %
                  (run, s, r["cpu"][-1], r["wall"][-1], var), flush=True)
    med = {s: {k: statistics.median(v) for k, v in res[s].items() if k != "mean"} for s in samplers}
    # The least CPU time of each process over the runs: what a shared machine's other work did
    # not inflate (the figure to read when the load is high).
    for s in samplers:
        med[s]["min_cpu"] = (min(res[s]["tn"]) - min(res[s]["t1"])) / (a.spp - 1)
    print("\n| %s, %dx%d, %d spp, medians of %d | tree | power | tree / power |" % (os.path.basename(a.scene), a.width, a.height, a.spp, a.runs))
    print("|---|---|---|---|")
    for k, label in [("cpu", "CPU s per sample"), ("min_cpu", "CPU s per sample, least process times"),
                     ("wall", "wall s per sample"), ("var", "relative variance per sample")]:
        print("| %s | %.4g | %.4g | %.3f |" % (label, med["tree"][k], med["power"][k], med["tree"][k] / med["power"][k]))
    mt, mp = res["tree"]["mean"][-1], res["power"]["mean"][-1]
    print("| image mean R, G, B | %s | %s | %s |" % (", ".join("%.4f" % v for v in mt), ", ".join("%.4f" % v for v in mp),
                                                   ", ".join("%.3f" % (u / v if v else 1.0) for u, v in zip(mt, mp))))
    eff = (med["power"]["var"] * med["power"]["cpu"]) / (med["tree"]["var"] * med["tree"]["cpu"])
    eff_min = (med["power"]["var"] * med["power"]["min_cpu"]) / (med["tree"]["var"] * med["tree"]["min_cpu"])
    print("| **time to equal noise, power / tree (CPU; least times)** | | | **%.2f; %.2f** |" % (eff, eff_min))
    print("\nimages in", out)


if __name__ == "__main__":
    main()
