#!/usr/bin/env python3
"""Generates the textured benchmark scene of issue 23 (a Sponza-class courtyard) outside git.

    python3 bench/make_textured_scene.py [--samples DIR] [--out DIR] [--small]

A courtyard of generated geometry (a tiled floor, four walls, 64 columns, about 270k triangles,
36 generated textures of 1-4 M texels: base colour JPEG, normal PNG, metallic-roughness JPEG per
material), one emissive panel of 16,384 triangles whose emissive texture is black but for a few
bright tiles (the DamagedHelmet case of the issue: most emissive triangles emit nothing), and the
textured Khronos sample models found in --samples (default $ORBITRACE_GLTF_SAMPLES, else
bench/data/samples: link or copy the Khronos glTF-Sample-Assets models' folders there),
placed in the courtyard. The models are merged into one
glTF whose buffers and images point back at the sample folders (nothing is copied).

Writes DIR/textured.gltf, DIR/textured.bin and DIR/textures/*.{jpg,png} (default
bench/data/textured/, which .gitignore keeps out of git); needs oiiotool (openimageio-tools).
Exits with status 0 and a message on stderr, writing nothing, when the sample models are missing,
so that scripts calling it can skip the textured benchmark cleanly. --small makes the textures
4x smaller a side (a quick look).
"""
import argparse
import copy
import json
import math
import os
import shutil
import struct
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)

# (model folder, gltf path inside it, scale, translation x, z, rotation about +Y in degrees)
MODELS = [
    ("ToyCar", "glTF/ToyCar.gltf", 40.0, -6.0, 4.0, 30.0),
    ("SheenChair", "glTF/SheenChair.gltf", 3.0, 5.0, 5.0, -40.0),
    ("MaterialsVariantsShoe", "glTF/MaterialsVariantsShoe.gltf", 10.0, 2.0, 1.0, 90.0),
    ("IridescenceLamp", "glTF/IridescenceLamp.gltf", 6.0, -2.0, -2.0, 0.0),
    ("GlassVaseFlowers", "glTF/GlassVaseFlowers.gltf", 6.0, 7.0, -3.0, 0.0),
    ("NormalTangentTest", "glTF/NormalTangentTest.gltf", 1.5, -8.0, -6.0, 20.0),
]


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def make_textures(out, small):
    """36 material textures and one emissive texture through oiiotool; returns their file names."""
    tdir = os.path.join(out, "textures")
    os.makedirs(tdir, exist_ok=True)
    big, mid = (512, 256) if small else (2048, 1024)
    names = []
    for i in range(12):
        h = i / 12.0
        c1 = [0.5 + 0.4 * math.cos(2 * math.pi * (h + k / 3.0)) for k in range(3)]
        c2 = [0.8 * c for c in reversed(c1)]
        base = f"textures/base_{i:02d}.jpg"
        run(["oiiotool", "--pattern", f"checker:width={16 + 8 * i}:height={16 + 8 * i}:color1={','.join(f'{c:.3f}' for c in c1)}"
             f":color2={','.join(f'{c:.3f}' for c in c2)}", f"{big}x{big}", "3",
             "--pattern", f"noise:type=gaussian:mean=0:stddev=0.08:seed={i}", f"{big}x{big}", "3", "--add",
             "--clamp:min=0:max=1", "-d", "uint8", "-o", os.path.join(out, base)])
        normal = f"textures/normal_{i:02d}.png"
        run(["oiiotool", "--pattern", "constant:color=0.5,0.5,1", f"{mid}x{mid}", "3",
             "--pattern", f"noise:type=gaussian:mean=0:stddev=0.06:seed={100 + i}", f"{mid}x{mid}", "3", "--add",
             "--clamp:min=0:max=1", "-d", "uint8", "-o", os.path.join(out, normal)])
        mr = f"textures/mr_{i:02d}.jpg"
        run(["oiiotool", "--pattern", f"checker:width=64:height=64:color1=0,0.9,0:color2=0,0.3,{0.1 * (i % 3):.1f}",
             f"{mid}x{mid}", "3", "-d", "uint8", "-o", os.path.join(out, mr)])
        names.append((base, normal, mr))
    # Black but for six bright tiles, 2.3 % of the texels.
    emissive = "textures/emissive.png"
    n = mid
    cmd = ["oiiotool", "--pattern", "constant:color=0,0,0", f"{n}x{n}", "3"]
    for k in range(6):
        x0, y0 = (k * 149) % (n - n // 16), (k * 311) % (n - n // 16)
        cmd += [f"--box:color=1,0.9,0.7:fill=1", f"{x0},{y0},{x0 + n // 16},{y0 + n // 16}"]
    run(cmd + ["-d", "uint8", "-o", os.path.join(out, emissive)])
    return names, emissive


class Geometry:
    """Meshes of the courtyard, written into one binary buffer."""

    def __init__(self):
        self.data = bytearray()
        self.views, self.accessors, self.meshes = [], [], []

    def _add(self, fmt, rows, ncomp, comp_type, target, kind, minmax=False):
        while len(self.data) % 4:
            self.data.append(0)
        offset = len(self.data)
        for r in rows:
            self.data += struct.pack(fmt, *r) if isinstance(r, tuple) else struct.pack(fmt, r)
        self.views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(self.data) - offset, "target": target})
        acc = {"bufferView": len(self.views) - 1, "componentType": comp_type, "count": len(rows), "type": kind}
        if minmax:
            acc["min"] = [min(r[k] for r in rows) for k in range(ncomp)]
            acc["max"] = [max(r[k] for r in rows) for k in range(ncomp)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def mesh(self, name, positions, normals, uvs, indices, material):
        p = self._add("<3f", positions, 3, 5126, 34962, "VEC3", minmax=True)
        n = self._add("<3f", normals, 3, 5126, 34962, "VEC3")
        t = self._add("<2f", uvs, 2, 5126, 34962, "VEC2")
        i = self._add("<I", indices, 1, 5125, 34963, "SCALAR")
        self.meshes.append({"name": name, "primitives": [{"attributes": {"POSITION": p, "NORMAL": n, "TEXCOORD_0": t},
                                                          "indices": i, "material": material}]})
        return len(self.meshes) - 1


def grid(nu, nv, point, normal, uv_scale):
    """A (nu x nv)-quad grid: point(u, v) for u, v in [0, 1]."""
    pos, nor, uv, idx = [], [], [], []
    for j in range(nv + 1):
        for i in range(nu + 1):
            u, v = i / nu, j / nv
            pos.append(point(u, v))
            nor.append(normal(u, v))
            uv.append((u * uv_scale[0], v * uv_scale[1]))
    for j in range(nv):
        for i in range(nu):
            a = j * (nu + 1) + i
            for tri in ((a, a + nu + 1, a + 1), (a + 1, a + nu + 1, a + nu + 2)):
                # Counter-clockwise seen from the side the normals point to, as glTF defines the
                # front face: a wall whose winding disagrees with its NORMAL is seen from its back.
                e1 = [pos[tri[1]][k] - pos[tri[0]][k] for k in range(3)]
                e2 = [pos[tri[2]][k] - pos[tri[0]][k] for k in range(3)]
                cross = (e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0])
                n = [sum(nor[t][k] for t in tri) for k in range(3)]
                idx += tri if sum(cross[k] * n[k] for k in range(3)) >= 0 else (tri[0], tri[2], tri[1])
    return pos, nor, uv, idx


def courtyard(geo, materials, emissive_material):
    nodes = []
    size, height = 24.0, 8.0
    h = size / 2
    floor = grid(100, 100, lambda u, v: (-h + size * u, 0.0, -h + size * v), lambda u, v: (0.0, 1.0, 0.0), (12, 12))
    nodes.append({"name": "floor", "mesh": geo.mesh("floor", *floor, materials[0])})
    walls = [((-h, 0, -h), (size, 0, 0), (0, 0, 1)), ((h, 0, -h), (0, 0, size), (-1, 0, 0)),
             ((h, 0, h), (-size, 0, 0), (0, 0, -1)), ((-h, 0, h), (0, 0, -size), (1, 0, 0))]
    for k, (o, d, n) in enumerate(walls):
        w = grid(60, 20, lambda u, v, o=o, d=d: (o[0] + d[0] * u, height * v, o[2] + d[2] * u), lambda u, v, n=n: n, (6, 2))
        nodes.append({"name": f"wall_{k}", "mesh": geo.mesh(f"wall_{k}", *w, materials[1 + k])})
    # One column mesh per material, 64 columns placed as instances.
    radius, seg, rings = 0.35, 48, 40
    column_meshes = []
    for m in range(6):
        c = grid(seg, rings, lambda u, v: (radius * math.cos(2 * math.pi * u), height * v, radius * math.sin(2 * math.pi * u)),
                 lambda u, v: (math.cos(2 * math.pi * u), 0.0, math.sin(2 * math.pi * u)), (2, 8))
        column_meshes.append(geo.mesh(f"column_{m}", *c, materials[5 + m]))
    k = 0
    for i in range(8):
        for j in range(8):
            if 2 <= i <= 5 and 2 <= j <= 5:
                continue  # the middle of the courtyard stays open for the models
            x, z = -h + 1.5 + i * (size - 3) / 7, -h + 1.5 + j * (size - 3) / 7
            nodes.append({"name": f"column_{k}", "mesh": column_meshes[k % 6], "translation": [x, 0.0, z]})
            k += 1
    # Arches: a low-poly vault of the last material on top of the walls.
    vault = grid(200, 100, lambda u, v: (-h + size * u, height + 2.0 * math.sin(math.pi * v), -h + size * v),
                 lambda u, v: (0.0, -1.0, 0.0), (10, 10))
    nodes.append({"name": "vault_strip", "mesh": geo.mesh("vault", *vault, materials[11]), "translation": [0, 0.0, 0],
                  "scale": [1.0, 1.0, 0.25]})
    # The emissive panel: 16,384 triangles over a mostly black emissive texture.
    panel = grid(128, 64, lambda u, v: (-4.0 + 8.0 * u, 7.5, -4.0 + 4.0 * v), lambda u, v: (0.0, -1.0, 0.0), (1, 1))
    nodes.append({"name": "emissive_panel", "mesh": geo.mesh("emissive_panel", *panel, emissive_material)})
    return nodes


def offset_textures(obj, tex_offset):
    """Adds tex_offset to every textureInfo "index" inside a material (also inside extensions)."""
    if isinstance(obj, dict):
        for key, value in obj.items():
            if isinstance(value, dict) and key.endswith("Texture") and "index" in value:
                value["index"] += tex_offset
            offset_textures(value, tex_offset)
    elif isinstance(obj, list):
        for v in obj:
            offset_textures(v, tex_offset)


def merge_model(doc, model_path, out_dir, scale, tx, tz, rot_deg):
    with open(model_path) as f:
        m = json.load(f)
    base = os.path.dirname(model_path)
    off = {k: len(doc.setdefault(k, [])) for k in ("buffers", "bufferViews", "accessors", "images", "samplers",
                                                    "textures", "materials", "meshes", "nodes")}
    for b in m.get("buffers", []):
        b = dict(b)
        b["uri"] = os.path.relpath(os.path.join(base, b["uri"]), out_dir)
        doc["buffers"].append(b)
    for v in m.get("bufferViews", []):
        v = dict(v, buffer=v["buffer"] + off["buffers"])
        doc["bufferViews"].append(v)
    for a in m.get("accessors", []):
        a = copy.deepcopy(a)
        if "bufferView" in a:
            a["bufferView"] += off["bufferViews"]
        if "sparse" in a:
            a["sparse"]["indices"]["bufferView"] += off["bufferViews"]
            a["sparse"]["values"]["bufferView"] += off["bufferViews"]
        doc["accessors"].append(a)
    for im in m.get("images", []):
        im = dict(im)
        if "uri" in im:
            im["uri"] = os.path.relpath(os.path.join(base, im["uri"]), out_dir)
        if "bufferView" in im:
            im["bufferView"] += off["bufferViews"]
        doc["images"].append(im)
    doc["samplers"] += m.get("samplers", [])
    for t in m.get("textures", []):
        t = {k: v for k, v in t.items() if k != "extensions"}
        if "source" in t:
            t["source"] += off["images"]
        if "sampler" in t:
            t["sampler"] += off["samplers"]
        doc["textures"].append(t)
    for mat in m.get("materials", []):
        mat = copy.deepcopy(mat)
        offset_textures(mat, off["textures"])
        doc["materials"].append(mat)
    for mesh in m.get("meshes", []):
        mesh = copy.deepcopy(mesh)
        for p in mesh["primitives"]:
            p["attributes"] = {k: v + off["accessors"] for k, v in p["attributes"].items()}
            if "indices" in p:
                p["indices"] += off["accessors"]
            if "material" in p:
                p["material"] += off["materials"]
            p.pop("extensions", None)  # KHR_materials_variants mappings
            for t in p.get("targets", []):
                for k in t:
                    t[k] += off["accessors"]
        doc["meshes"].append(mesh)
    for n in m.get("nodes", []):
        n = {k: v for k, v in n.items() if k not in ("camera", "skin", "extensions", "weights")}
        if "mesh" in n:
            n["mesh"] += off["meshes"]
        if "children" in n:
            n["children"] = [c + off["nodes"] for c in n["children"]]
        doc["nodes"].append(n)
    roots = m["scenes"][m.get("scene", 0)]["nodes"]
    a = math.radians(rot_deg) / 2
    doc["nodes"].append({"name": os.path.basename(model_path), "translation": [tx, 0.0, tz], "scale": [scale] * 3,
                         "rotation": [0.0, math.sin(a), 0.0, math.cos(a)], "children": [r + off["nodes"] for r in roots]})
    for key in ("extensionsUsed",):
        for e in m.get(key, []):
            if e not in doc.setdefault(key, []) and e not in ("KHR_materials_variants", "KHR_lights_punctual"):
                doc[key].append(e)
    return len(doc["nodes"]) - 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", default=os.environ.get("ORBITRACE_GLTF_SAMPLES", os.path.join(HERE, "data", "samples")))
    ap.add_argument("--out", default=os.path.join(HERE, "data", "textured"))
    ap.add_argument("--small", action="store_true")
    args = ap.parse_args()
    missing = [name for name, rel, *_ in MODELS if not os.path.isfile(os.path.join(args.samples, name, rel))]
    if missing:
        print(f"make_textured_scene.py: skipped: sample models missing in {args.samples}: {', '.join(missing)}",
              file=sys.stderr)
        return 0
    if not shutil.which("oiiotool"):
        print("make_textured_scene.py: skipped: oiiotool not found (apt install openimageio-tools)", file=sys.stderr)
        return 0
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    tex_names, emissive_name = make_textures(out, args.small)

    doc = {"asset": {"version": "2.0", "generator": "orbitrace bench/make_textured_scene.py"},
           "extensionsUsed": [], "buffers": [], "bufferViews": [], "accessors": [], "images": [], "samplers": [{}],
           "textures": [], "materials": [], "meshes": [], "nodes": [], "scenes": [{"nodes": []}], "scene": 0}
    materials = []
    for i, (b, n, mr) in enumerate(tex_names):
        t0 = len(doc["textures"])
        for uri in (b, n, mr):
            doc["images"].append({"uri": uri})
            doc["textures"].append({"source": len(doc["images"]) - 1, "sampler": 0})
        doc["materials"].append({"name": f"courtyard_{i}",
                                 "pbrMetallicRoughness": {"baseColorTexture": {"index": t0},
                                                          "metallicRoughnessTexture": {"index": t0 + 2}},
                                 "normalTexture": {"index": t0 + 1}})
        materials.append(len(doc["materials"]) - 1)
    doc["images"].append({"uri": emissive_name})
    doc["textures"].append({"source": len(doc["images"]) - 1, "sampler": 0})
    doc["materials"].append({"name": "emissive_panel", "emissiveFactor": [1, 1, 1], "doubleSided": True, "emissiveTexture": {"index": len(doc["textures"]) - 1},
                             "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 40.0}},
                             "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.1, 0.1, 1]}})
    doc["extensionsUsed"].append("KHR_materials_emissive_strength")
    emissive_material = len(doc["materials"]) - 1

    geo = Geometry()
    doc["buffers"].append({"uri": "textured.bin", "byteLength": 0})
    roots = []
    for n in courtyard(geo, materials, emissive_material):
        doc["nodes"].append(n)
        roots.append(len(doc["nodes"]) - 1)
    doc["bufferViews"] += geo.views
    doc["accessors"] += geo.accessors
    doc["meshes"] += geo.meshes
    doc["buffers"][0]["byteLength"] = len(geo.data)
    for name, rel, scale, tx, tz, rot in MODELS:
        roots.append(merge_model(doc, os.path.join(args.samples, name, rel), out, scale, tx, tz, rot))
    # The camera: inside the courtyard, looking across it and slightly down.
    a = math.radians(-12) / 2
    b = math.radians(-35) / 2
    qy = (0.0, math.sin(b), 0.0, math.cos(b))
    qx = (math.sin(a), 0.0, 0.0, math.cos(a))
    q = (qy[3] * qx[0], qy[1] * qx[3], -qy[1] * qx[0], qy[3] * qx[3])  # qy * qx
    doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": math.radians(60), "aspectRatio": 4 / 3,
                                                              "znear": 0.05}}]
    doc["nodes"].append({"name": "camera", "camera": 0, "translation": [-7.5, 4.0, 10.0], "rotation": list(q)})
    roots.append(len(doc["nodes"]) - 1)
    doc["scenes"][0]["nodes"] = roots
    for k in ("extensionsUsed",):
        if not doc[k]:
            del doc[k]
    with open(os.path.join(out, "textured.bin"), "wb") as f:
        f.write(geo.data)
    with open(os.path.join(out, "textured.gltf"), "w") as f:
        json.dump(doc, f, indent=1)
    print(f"wrote {os.path.join(out, 'textured.gltf')} ({len(doc['images'])} images, {len(doc['meshes'])} meshes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
