#!/usr/bin/python3
"""`orbitrace denoise --temporal` on a turntable: each frame's relMSE raw, denoised alone and
denoised with its neighbours, against its own converged render (docs/denoising.md's table).

    /usr/bin/python3 bench/temporal_orbit.py [MODEL.gltf] [--frames 8] [--width 200 --height 150]
        [--spp 16] [--ref-spp 2048] [--radius 3] [--out DIR] [--orbitrace build/orbitrace]

MODEL defaults to the repository's tests/data/models/MetalRoughSpheresNoTextures (Khronos, its
licence beside it); the docs' second model is the Khronos sample ToyCar (glTF/ToyCar.gltf, 240x180).
Method: `render --orbit y` (3 degrees a frame) `--env studio`, frames 0..N-1 at --spp with
`--aov albedo,normal,position,halves`; the same frames at --ref-spp with another seed as the
references (kept in OUT/ref and reused when their header says the same model, size and spp);
`orbitrace denoise` of the frames alone and with `--temporal R`. relMSE = mean of
(x - ref)^2 / (ref^2 + 0.01) over pixels and channels. Prints a markdown table.
"""
import argparse
import os
import subprocess
import sys

import numpy as np
import OpenImageIO as oiio

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(cmd):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit("failed: " + " ".join(cmd) + "\n" + r.stderr)


def beauty(path):
    buf = oiio.ImageBuf(path)
    spec = buf.spec()
    names = list(spec.channelnames)
    pixels = buf.get_pixels(oiio.FLOAT).reshape(spec.height, spec.width, spec.nchannels)
    return pixels[:, :, [names.index(c) for c in "RGB"]]


def rel_mse(x, ref):
    return float(np.mean((x - ref) ** 2 / (ref ** 2 + 0.01)))


def command_line(path):
    spec = oiio.ImageInput.open(path).spec()
    return spec.get_string_attribute("orbitrace:commandLine")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", nargs="?", default=os.path.join(
        ROOT, "tests/data/models/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf"))
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--width", type=int, default=200)
    ap.add_argument("--height", type=int, default=150)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--ref-spp", type=int, default=2048)
    ap.add_argument("--radius", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(ROOT, "bench/refs/temporal_orbit"))  # gitignored
    ap.add_argument("--orbitrace", default=os.path.join(ROOT, "build/orbitrace"))
    a = ap.parse_args()
    name = os.path.splitext(os.path.basename(a.model))[0]
    out = os.path.join(a.out, f"{name}_{a.width}x{a.height}")
    frames = f"0-{a.frames - 1}"
    common = ["--orbit", "y", "--frames", frames, "--width", str(a.width), "--height", str(a.height),
              "--env", "studio", "--quiet", "--overwrite"]
    pattern = lambda d: os.path.join(out, d, "frame_####.exr")
    file = lambda d, f: os.path.join(out, d, f"frame_{f:04d}.exr")
    # References: rendered once, reused while their command line matches.
    ref_cmd = [a.orbitrace, "render", a.model] + common + ["--spp", str(a.ref_spp), "--seed", "9", "--out", pattern("ref")]
    fresh = all(os.path.exists(file("ref", f)) and f"--spp {a.ref_spp}" in command_line(file("ref", f))
                and a.model in command_line(file("ref", f)) for f in range(a.frames))
    if not fresh:
        run(ref_cmd)
    run([a.orbitrace, "render", a.model] + common + ["--spp", str(a.spp), "--aov", "albedo,normal,position,halves",
                                                     "--out", pattern("in")])
    run([a.orbitrace, "denoise", pattern("in"), "--out", pattern("alone"), "--overwrite", "--quiet"])
    run([a.orbitrace, "denoise", pattern("in"), "--out", pattern("temporal"), "--temporal", str(a.radius),
         "--overwrite", "--quiet"])
    print(f"{name}, {a.width}x{a.height}, {a.spp} spp, --orbit y (3 deg a frame), --env studio, "
          f"against {a.ref_spp} spp; relMSE per frame")
    print(f"| frame | raw | denoised alone | `--temporal {a.radius}` | temporal / alone |")
    print("|---|---|---|---|---|")
    ratios = []
    for f in range(a.frames):
        ref = beauty(file("ref", f))
        raw, alone, temporal = (rel_mse(beauty(file(d, f)), ref) for d in ("in", "alone", "temporal"))
        ratios.append(temporal / alone)
        print(f"| {f} | {raw:.6f} | {alone:.6f} | {temporal:.6f} | {temporal / alone:.2f} |")
    print(f"geometric mean of temporal / alone: {float(np.exp(np.mean(np.log(ratios)))):.3f}")


if __name__ == "__main__":
    main()
