#!/usr/bin/python3
"""orbitrace side by side with Blender Cycles on Khronos sample models (docs/rendering.md's table).

    /usr/bin/python3 bench/compare_models.py SAMPLES_DIR [--out DIR] [--only NAME ...]

SAMPLES_DIR holds the models as the Khronos sample repository lays them out (MODEL/glTF/MODEL.gltf,
MODEL/glTF-Draco/..., MODEL/glTF-Quantized/...). Needs build/orbitrace and Debian's blender
(bash tools/install_deps.sh --bench). For each model, the method of the table:
  - orbitrace: --camera auto --env 1,1,1, 160x120, 64 spp, --float, 2 threads;
  - Cycles: bench/cycles/render_cycles.py in principled mode from the pose orbitrace wrote in its
    header (orbitrace:cameraPosition, orbitrace:cameraQuatWXYZ, orbitrace:yfovDeg), same sky;
  - on the pixels the model covers (orbitrace's A = 1): the per-channel mean ratio orbitrace /
    Cycles, and the correlation of the 8x8-block mean colours (blocks at least 3/4 covered).
Where Blender cannot read a file (Draco: Debian's Blender lacks libextern_draco.so) Cycles renders
the same model from another encoding; a KHR_materials_variants variant is rendered by orbitrace
with --variant and by Cycles from a copy of the file whose default materials are the variant's.
A case may pass render_cycles.py extra flags (CYCLES_FLAGS).
Writes DIR/NAME.orbitrace.exr, .cycles.exr and a side-by-side NAME.png (sRGB) to look at.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import OpenImageIO as oiio

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# name, orbitrace file, orbitrace flags, Cycles file (None: the same), variant for Cycles's copy
CASES = [
    ("BoxVertexColors", "BoxVertexColors/glTF/BoxVertexColors.gltf", [], None, None),
    ("IridescenceLamp", "IridescenceLamp/glTF/IridescenceLamp.gltf", [], None, None),
    ("IridescenceLamp-gltfmix", "IridescenceLamp/glTF/IridescenceLamp.gltf", [], None, None),
    ("MaterialsVariantsShoe", "MaterialsVariantsShoe/glTF/MaterialsVariantsShoe.gltf", [], None, None),
    ("MaterialsVariantsShoe-beach", "MaterialsVariantsShoe/glTF/MaterialsVariantsShoe.gltf", ["--variant", "beach"], None, "beach"),
    ("MorphPrimitivesTest", "MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf", [], None, None),
    ("MorphPrimitivesTest-Draco", "MorphPrimitivesTest/glTF-Draco/MorphPrimitivesTest.gltf", [],
     "MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf", None),
    ("SimpleMorph", "SimpleMorph/glTF/SimpleMorph.gltf", [], None, None),
    ("Avocado-Quantized", "Avocado/glTF-Quantized/Avocado.gltf", [], None, None),
    ("Avocado-Draco", "Avocado/glTF-Draco/Avocado.gltf", [], "Avocado/glTF-Quantized/Avocado.gltf", None),
]
# Extra render_cycles.py flags per case. IridescenceLamp-gltfmix: its glass is half metallic, which
# Blender 3.4's Principled BSDF darkens (metallic counted twice); rebuilt as the glTF mix of glass and
# metal, Cycles shows what the extension defines (docs/rendering.md).
CYCLES_FLAGS = {"IridescenceLamp-gltfmix": ["--gltf-metal-mix"]}
W, H, SPP = 160, 120, 64


def read(path):
    inp = oiio.ImageInput.open(path)
    if inp is None:
        sys.exit("cannot open %s: %s" % (path, oiio.geterror()))
    spec = inp.spec()
    px = inp.read_image(oiio.FLOAT).astype(np.float64)
    inp.close()
    idx = {c: i for i, c in enumerate(spec.channelnames)}
    rgb = np.stack([px[:, :, idx[c]] for c in "RGB"], axis=-1)
    alpha = px[:, :, idx["A"]] if "A" in idx else np.ones(rgb.shape[:2])
    attrs = {a.name: a.value for a in spec.extra_attribs}
    return rgb, alpha, attrs


def variant_copy(src, variant, tmp):
    """A copy of src (its folder's files linked) whose primitives use `variant`'s materials."""
    folder = os.path.dirname(src)
    for f in os.listdir(folder):
        os.symlink(os.path.join(folder, f), os.path.join(tmp, f))
    with open(src) as f:
        doc = json.load(f)
    names = [v["name"] for v in doc["extensions"]["KHR_materials_variants"]["variants"]]
    vi = names.index(variant)
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            ext = prim.get("extensions", {}).pop("KHR_materials_variants", None)
            for mapping in (ext or {}).get("mappings", []):
                if vi in mapping["variants"]:
                    prim["material"] = mapping["material"]
    out = os.path.join(tmp, "variant_" + os.path.basename(src))
    with open(out, "w") as f:
        json.dump(doc, f)
    return out


def compare(o_rgb, alpha, c_rgb):
    covered = alpha >= 0.999
    ratio = [o_rgb[..., c][covered].mean() / max(c_rgb[..., c][covered].mean(), 1e-12) for c in range(3)]
    ob, cb = [], []
    for y in range(0, H - 7, 8):
        for x in range(0, W - 7, 8):
            m = covered[y:y + 8, x:x + 8]
            if m.mean() < 0.75:
                continue
            ob.append(o_rgb[y:y + 8, x:x + 8][m].mean(axis=0))
            cb.append(c_rgb[y:y + 8, x:x + 8][m].mean(axis=0))
    corr = float(np.corrcoef(np.ravel(ob), np.ravel(cb))[0, 1]) if len(ob) > 1 else float("nan")
    return ratio, corr, int(covered.sum()), len(ob)


def side_by_side(a, b, path):
    both = np.concatenate([a, b], axis=1)
    srgb = np.where(both <= 0.0031308, 12.92 * both, 1.055 * np.power(np.clip(both, 0.0031308, None), 1 / 2.4) - 0.055)
    img = (np.clip(srgb, 0, 1) * 255 + 0.5).astype(np.uint8)
    out = oiio.ImageOutput.create(path)
    out.open(path, oiio.ImageSpec(img.shape[1], img.shape[0], 3, oiio.UINT8))
    out.write_image(img)
    out.close()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("samples")
    ap.add_argument("--out", default="compare_models_out")
    ap.add_argument("--only", nargs="*")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    orbitrace = os.path.join(ROOT, "build", "orbitrace")
    cycles_py = os.path.join(ROOT, "bench", "cycles", "render_cycles.py")
    print("| model | mean ratio R, G, B | block correlation | covered pixels, blocks |")
    print("|---|---|---|---|")
    for name, ofile, oflags, cfile, variant in CASES:
        if a.only and name not in a.only:
            continue
        o_exr = os.path.join(a.out, name + ".orbitrace.exr")
        c_exr = os.path.join(a.out, name + ".cycles.exr")
        subprocess.run([orbitrace, "render", os.path.join(a.samples, ofile), "-o", o_exr, "--camera", "auto",
                        "--env", "1,1,1", "--width", str(W), "--height", str(H), "--spp", str(SPP), "--float",
                        "--threads", "2", "--overwrite", "-q"] + oflags, check=True)
        o_rgb, alpha, attrs = read(o_exr)
        pos = list(attrs["orbitrace:cameraPosition"])
        quat = list(attrs["orbitrace:cameraQuatWXYZ"])
        yfov = float(attrs["orbitrace:yfovDeg"])
        with tempfile.TemporaryDirectory() as tmp:
            scene = os.path.join(a.samples, cfile or ofile)
            if variant:
                scene = variant_copy(scene, variant, tmp)
            subprocess.run(["blender", "-b", "--factory-startup", "-noaudio", "--python", cycles_py, "--",
                            "--scene", scene, "--out", c_exr, "--spp", str(SPP), "--width", str(W), "--height", str(H),
                            "--threads", "2", "--material-mode", "principled", "--env", "1,1,1",
                            "--cam-pos", *map(str, pos), "--cam-quat", *map(str, quat), "--yfov", str(yfov)]
                           + CYCLES_FLAGS.get(name, []),
                           check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        c_rgb, _, _ = read(c_exr)
        ratio, corr, n, blocks = compare(o_rgb, alpha, c_rgb)
        side_by_side(o_rgb, c_rgb, os.path.join(a.out, name + ".png"))
        print("| %s | %.2f, %.2f, %.2f | %.3f | %d, %d |" % (name, *ratio, corr, n, blocks), flush=True)


if __name__ == "__main__":
    main()
