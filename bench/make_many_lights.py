#!/usr/bin/env python3
"""Generates the many-lights benchmark scene of the light tree (issue 23) outside git.

    python3 bench/make_many_lights.py [--out DIR] [--lights N] [--seed S]

A grey floor 40 m x 40 m, a dozen boxes and pillars, and N (default 400) small emissive quads
of varied colours and strengths (0.5-50, x100 from the dimmest to the brightest, log-uniform) spread
over the whole floor: a third hang face-down 0.5-2.5 m up (lamps), a third stand upright
facing a random horizontal direction (panels), a third lie face-up just above the floor (floor
lights). The scene's camera stands at one corner, 1.7 m up, looking across the floor, so that
every shading point sees a few near emitters and hundreds of far ones: the case where choosing
emitters by power alone wastes most light samples and a light tree does not. No environment
(render it with the default black one).

Writes DIR/many_lights.gltf with its buffer embedded (default bench/data/many_lights/, which
.gitignore keeps out of git). Deterministic for a given --lights and --seed.
"""
import argparse
import base64
import json
import math
import os
import random
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def quad(o, du, dv):
    """Four corners o, o+du, o+du+dv, o+dv; the normal is du x dv (glTF winding)."""
    return [o, add(o, du), add(add(o, du), dv), add(o, dv)]


def add(a, b):
    return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]


def scale(a, s):
    return [a[0] * s, a[1] * s, a[2] * s]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def normalize(a):
    n = math.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2)
    return [a[0] / n, a[1] / n, a[2] / n]


def box(lo, hi):
    """Six outward-facing quads of an axis-aligned box."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    dx, dy, dz = [x1 - x0, 0, 0], [0, y1 - y0, 0], [0, 0, z1 - z0]
    return [
        quad([x0, y0, z1], dx, dy),  # +Z
        quad([x1, y0, z0], scale(dx, -1), dy),  # -Z
        quad([x1, y0, z1], scale(dz, -1), dy),  # +X
        quad([x0, y0, z0], dz, dy),  # -X
        quad([x0, y1, z1], dx, scale(dz, -1)),  # +Y
        quad([x0, y0, z0], dx, dz),  # -Y
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(HERE, "data", "many_lights"))
    ap.add_argument("--lights", type=int, default=400)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = random.Random(args.seed)

    # primitives: (list of quads, material index)
    prims = []
    materials = [
        {"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.6, 0.6, 1], "metallicFactor": 0, "roughnessFactor": 1}},
        {"name": "boxes", "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.45, 0.3, 1], "metallicFactor": 0, "roughnessFactor": 0.6}},
    ]
    prims.append(([quad([-20, 0, 20], [40, 0, 0], [0, 0, -40])], 0))
    boxes = []
    for _ in range(12):
        cx, cz = rng.uniform(-15, 15), rng.uniform(-15, 15)
        w, h = rng.uniform(0.5, 2.0), rng.choice([rng.uniform(0.5, 1.5), rng.uniform(3, 5)])
        boxes += box([cx - w / 2, 0, cz - w / 2], [cx + w / 2, h, cz + w / 2])
    prims.append((boxes, 1))

    # Emissive materials: a palette of 16 colours x strengths; each light picks one.
    palette = []
    for k in range(16):
        hue = k / 16.0
        rgb = [0.5 + 0.5 * math.cos(2 * math.pi * (hue + o)) for o in (0.0, 1 / 3, 2 / 3)]
        strength = 10 ** rng.uniform(-0.3, 1.7)  # 0.5-50
        materials.append({
            "name": "light_%d" % k,
            "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0, "roughnessFactor": 1},
            "emissiveFactor": [round(c, 4) for c in rgb],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": round(strength, 3)}},
        })
        palette.append(2 + k)
    lights = {m: [] for m in palette}
    for i in range(args.lights):
        x, z = rng.uniform(-19, 19), rng.uniform(-19, 19)
        s = rng.uniform(0.15, 0.4)
        kind = i % 3
        if kind == 0:  # hanging, face down
            y = rng.uniform(0.5, 2.5)
            q = quad([x, y, z], [s, 0, 0], [0, 0, s])  # (s,0,0) x (0,0,s) = -Y
        elif kind == 1:  # upright panel facing a random horizontal direction
            a = rng.uniform(0, 2 * math.pi)
            n = [math.sin(a), 0, math.cos(a)]
            t = cross([0, 1, 0], n)  # t x up = n
            q = quad([x, rng.uniform(0.2, 1.5), z], scale(t, s), [0, s, 0])
        else:  # floor light, face up, just above the floor
            q = quad([x, 0.02, z], [s, 0, 0], [0, 0, -s])  # (s,0,0) x (0,0,-s) = +Y
        lights[rng.choice(palette)].append(q)
    for m in palette:
        if lights[m]:
            prims.append((lights[m], m))

    # One buffer: per primitive positions, normals (flat), indices.
    blob = bytearray()
    accessors, views, gltf_prims = [], [], []

    def push(data, target, count, comp, typ, mn=None, mx=None):
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
        blob.extend(data)
        acc = {"bufferView": len(views) - 1, "componentType": comp, "count": count, "type": typ}
        if mn is not None:
            acc["min"], acc["max"] = mn, mx
        accessors.append(acc)
        return len(accessors) - 1

    for quads, mat in prims:
        pos, nrm, idx = [], [], []
        for q in quads:
            n = normalize(cross([q[1][i] - q[0][i] for i in range(3)], [q[3][i] - q[0][i] for i in range(3)]))
            b = len(pos)
            pos += q
            nrm += [n] * 4
            idx += [b, b + 1, b + 2, b, b + 2, b + 3]
        mn = [min(p[i] for p in pos) for i in range(3)]
        mx = [max(p[i] for p in pos) for i in range(3)]
        a_pos = push(b"".join(struct.pack("<3f", *p) for p in pos), 34962, len(pos), 5126, "VEC3", mn, mx)
        a_nrm = push(b"".join(struct.pack("<3f", *p) for p in nrm), 34962, len(nrm), 5126, "VEC3")
        a_idx = push(struct.pack("<%dI" % len(idx), *idx), 34963, len(idx), 5125, "SCALAR")
        gltf_prims.append({"attributes": {"POSITION": a_pos, "NORMAL": a_nrm}, "indices": a_idx, "material": mat})

    # Camera at a corner, 1.7 m up, looking across the floor towards the far corner, 12 degrees down.
    # rotation = R_y(yaw) R_x(pitch) as a quaternion (x, y, z, w): R_y(-45 deg) turns the camera's
    # -Z to (1, 0, -1) / sqrt 2, R_x(-12 deg) tilts it down.
    yaw, pitch = math.radians(-45.0), math.radians(-12.0)
    qy = [0, math.sin(yaw / 2), 0, math.cos(yaw / 2)]
    qx = [math.sin(pitch / 2), 0, 0, math.cos(pitch / 2)]

    def qmul(a, b):
        ax, ay, az, aw = a
        bx, by, bz, bw = b
        return [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz]

    rot = qmul(qy, qx)
    gltf = {
        "asset": {"version": "2.0", "generator": "orbitrace bench/make_many_lights.py"},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0, "name": "many_lights"},
                  {"camera": 0, "name": "camera", "translation": [-18.0, 1.7, 18.0], "rotation": [round(v, 7) for v in rot]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": math.radians(55.0), "znear": 0.05, "aspectRatio": 4 / 3}}],
        "meshes": [{"primitives": gltf_prims}],
        "materials": materials,
        "buffers": [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}],
        "bufferViews": views,
        "accessors": accessors,
    }
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "many_lights.gltf")
    with open(path, "w") as f:
        json.dump(gltf, f)
    print("%s: %d emissive quads, %d triangles" % (path, args.lights, sum(len(q) for q, _ in prims) * 2))


if __name__ == "__main__":
    main()
