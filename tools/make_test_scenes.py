#!/usr/bin/env python3
"""Writes the small analytic test scenes under scenes/ (standard library only; reruns give
byte-identical files). Each scene's glTF asset.extras say what an exact render must show.

  scenes/furnace_sphere.gltf           white-furnace sphere: albedo-1 Lambert
  scenes/test/furnace_ggx_sphere.gltf  the same sphere as a white GGX metal at roughness 1
  scenes/test/furnace_dielectric_sphere.gltf  the same sphere as a white dielectric at roughness 0.3
  scenes/test/unlit_sphere.gltf        the same sphere, KHR_materials_unlit (required), base colour 0.25, 0.5, 0.75
  scenes/test/plane_directional.gltf   albedo-0.5 Lambert plane under a directional light, E = 3 lux
  scenes/test/plane_point.gltf         the same plane under a point light of 10 cd, 1 m above
  scenes/blog_scene.gltf               the scene of the quaternion-camera blog's orbits: a cube with a
                                       different colour on each face at the origin, small markers
                                       on the six axes, a pivot marker at (-0.5, 0, 0), a checker
                                       ground below the camera's reach, and two lights
"""
import base64
import json
import math
import os
import struct

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenes")


class Builder:
    def __init__(self):
        self.buf = bytearray()
        self.views, self.accessors, self.meshes = [], [], []

    def _add(self, data, target, comp, count, typ, minmax=None):
        while len(self.buf) % 4:
            self.buf.append(0)
        off = len(self.buf)
        self.buf += data
        self.views.append({"buffer": 0, "byteOffset": off, "byteLength": len(data), "target": target})
        acc = {"bufferView": len(self.views) - 1, "componentType": comp, "count": count, "type": typ}
        if minmax:
            acc["min"], acc["max"] = minmax
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def multi_mesh(self, name, parts):
        """parts: list of (positions, normals, indices, material) -> one mesh, one primitive each."""
        prims = []
        for positions, normals, indices, material in parts:
            self.mesh("_tmp", positions, normals, indices, material)
            prims += self.meshes.pop()["primitives"]
        self.meshes.append({"name": name, "primitives": prims})
        return len(self.meshes) - 1

    def mesh(self, name, positions, normals, indices, material):
        flat = [c for p in positions for c in p]
        lo = [min(p[i] for p in positions) for i in range(3)]
        hi = [max(p[i] for p in positions) for i in range(3)]
        pa = self._add(struct.pack("<%df" % len(flat), *flat), 34962, 5126, len(positions), "VEC3", (lo, hi))
        nflat = [c for n in normals for c in n]
        na = self._add(struct.pack("<%df" % len(nflat), *nflat), 34962, 5126, len(normals), "VEC3")
        ia = self._add(struct.pack("<%dI" % len(indices), *indices), 34963, 5125, len(indices), "SCALAR")
        self.meshes.append({"name": name, "primitives": [
            {"attributes": {"POSITION": pa, "NORMAL": na}, "indices": ia, "material": material, "mode": 4}]})
        return len(self.meshes) - 1

    def gltf(self, extras, materials, nodes, scenes, cameras, extensions_used, lights=None):
        doc = {
            "asset": {"version": "2.0", "generator": "orbitrace tools/make_test_scenes.py", "extras": extras},
            "scene": 0, "scenes": scenes, "nodes": nodes, "meshes": self.meshes, "materials": materials,
            "accessors": self.accessors, "bufferViews": self.views,
            "buffers": [{"byteLength": len(self.buf),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.buf)).decode()}],
            "cameras": cameras,
        }
        if extensions_used:
            doc["extensionsUsed"] = extensions_used
        if lights:
            doc["extensions"] = {"KHR_lights_punctual": {"lights": lights}}
        return doc


def uv_sphere(radius, seg_u=64, seg_v=32):
    pos, nrm, idx = [], [], []
    for j in range(seg_v + 1):
        theta = math.pi * j / seg_v
        for i in range(seg_u + 1):
            phi = 2 * math.pi * i / seg_u
            n = (math.sin(theta) * math.cos(phi), math.cos(theta), -math.sin(theta) * math.sin(phi))
            nrm.append(n)
            pos.append(tuple(radius * c for c in n))
    for j in range(seg_v):
        for i in range(seg_u):
            a = j * (seg_u + 1) + i
            b = a + seg_u + 1
            if j != 0:
                idx += [a, b, a + 1]
            if j != seg_v - 1:
                idx += [a + 1, b, b + 1]
    return pos, nrm, idx


def lambert(name, rgb):
    return {"name": name, "pbrMetallicRoughness": {"baseColorFactor": list(rgb) + [1.0], "metallicFactor": 0.0,
                                                   "roughnessFactor": 1.0},
            "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}}


def write(path, doc):
    with open(path, "w") as f:
        json.dump(doc, f, indent=1, sort_keys=True)
        f.write("\n")


def furnace_sphere(ggx, dielectric=False):
    b = Builder()
    p, n, i = uv_sphere(1.0)
    b.mesh("sphere", p, n, i, 0)
    if dielectric:
        materials = [{"name": "white_dielectric_rough03",
                      "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.0,
                                               "roughnessFactor": 0.3}}]
        extras = {"expect": "in a uniform environment of radiance 1 (--env 1,1,1) the background is 1 and no "
                            "sphere pixel exceeds 1: a white dielectric (Lambert under GGX, ior 1.5) reflects "
                            "at most what it receives, at grazing angles too"}
        path = os.path.join(ROOT, "test", "furnace_dielectric_sphere.gltf")
    elif ggx:
        materials = [{"name": "white_ggx_metal_rough1",
                      "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 1.0,
                                               "roughnessFactor": 1.0}}]
        extras = {"expect": "in a uniform environment of radiance 1 (--env 1,1,1) the background is 1 and each "
                            "sphere pixel is the GGX model's directional albedo E(mu_o) <= 1 (no inter-reflection "
                            "on a convex object)"}
        path = os.path.join(ROOT, "test", "furnace_ggx_sphere.gltf")
    else:
        materials = [lambert("white_lambert", (1, 1, 1))]
        extras = {"expect": "in a uniform environment of radiance 1 (--env 1,1,1) every pixel is 1.0"}
        path = os.path.join(ROOT, "furnace_sphere.gltf")
    nodes = [{"name": "sphere", "mesh": 0}, {"name": "camera", "camera": 0, "translation": [0, 0, 4]}]
    cams = [{"type": "perspective", "perspective": {"yfov": 0.6, "aspectRatio": 1.0, "znear": 0.01}}]
    write(path, b.gltf(extras, materials, nodes, [{"nodes": [0, 1]}], cams, ["KHR_materials_specular"]))


def unlit_sphere():
    b = Builder()
    p, n, i = uv_sphere(1.0)
    b.mesh("sphere", p, n, i, 0)
    materials = [{"name": "unlit_blue", "pbrMetallicRoughness": {"baseColorFactor": [0.25, 0.5, 0.75, 1]},
                  "emissiveFactor": [1, 0, 0], "extensions": {"KHR_materials_unlit": {}}}]
    extras = {"expect": "every pixel the sphere covers is its base colour (0.25, 0.5, 0.75) in any environment: "
                        "unlit shows the base colour, reflects nothing and ignores emissiveFactor"}
    nodes = [{"name": "sphere", "mesh": 0}, {"name": "camera", "camera": 0, "translation": [0, 0, 4]}]
    cams = [{"type": "perspective", "perspective": {"yfov": 0.6, "aspectRatio": 1.0, "znear": 0.01}}]
    doc = b.gltf(extras, materials, nodes, [{"nodes": [0, 1]}], cams, ["KHR_materials_unlit"])
    doc["extensionsRequired"] = ["KHR_materials_unlit"]
    write(os.path.join(ROOT, "test", "unlit_sphere.gltf"), doc)


def plane(kind):
    b = Builder()
    s = 5.0
    b.mesh("plane", [(-s, 0, -s), (-s, 0, s), (s, 0, s), (s, 0, -s)], [(0, 1, 0)] * 4, [0, 1, 2, 0, 2, 3], 0)
    materials = [lambert("albedo_0.5", (0.5, 0.5, 0.5))]
    # Camera 2 m above, looking straight down (-Y): rotation of -90 deg about X.
    c = math.sqrt(0.5)
    nodes = [{"name": "plane", "mesh": 0},
             {"name": "camera", "camera": 0, "translation": [0, 2, 0], "rotation": [-c, 0, 0, c]}]
    if kind == "directional":
        # Light pointing straight down (its local -Z turned to -Y), E = 3 lux.
        nodes.append({"name": "sun", "rotation": [-c, 0, 0, c], "extensions": {"KHR_lights_punctual": {"light": 0}}})
        lights = [{"type": "directional", "intensity": 3.0, "color": [1, 1, 1]}]
        extras = {"expect": "radiance = albedo * E / pi = 0.5 * 3 / pi = 0.477465 everywhere on the plane"}
    else:
        nodes.append({"name": "bulb", "translation": [0, 1, 0], "extensions": {"KHR_lights_punctual": {"light": 0}}})
        lights = [{"type": "point", "intensity": 10.0, "color": [1, 1, 1]}]
        extras = {"expect": "radiance at plane point x = albedo/pi * I * cos(theta) / d^2 with d^2 = 1 + |x|^2, "
                            "cos(theta) = 1/d: 0.5/pi * 10 = 1.591549 below the bulb"}
    nodes_idx = list(range(len(nodes)))
    cams = [{"type": "perspective", "perspective": {"yfov": 0.5, "aspectRatio": 1.0, "znear": 0.01}}]
    write(os.path.join(ROOT, "test", "plane_%s.gltf" % kind),
          b.gltf(extras, materials, nodes, [{"nodes": nodes_idx}], cams,
                 ["KHR_materials_specular", "KHR_lights_punctual"], lights))


def box(lo, hi):
    """Axis-aligned box: 6 faces, 4 vertices each, outward normals; returns per-face parts."""
    faces = []
    for axis in range(3):
        for sign in (-1, 1):
            n = [0, 0, 0]
            n[axis] = sign
            u, v = [(a) for a in range(3) if a != axis]
            corners = []
            for cu, cv in ((0, 0), (1, 0), (1, 1), (0, 1)):
                p = [0, 0, 0]
                p[axis] = hi[axis] if sign > 0 else lo[axis]
                p[u] = hi[u] if cu else lo[u]
                p[v] = hi[v] if cv else lo[v]
                corners.append(tuple(p))
            # Counter-clockwise seen from outside.
            e1 = [corners[1][k] - corners[0][k] for k in range(3)]
            e2 = [corners[2][k] - corners[0][k] for k in range(3)]
            c = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
            idx = [0, 1, 2, 0, 2, 3] if sum(c[k] * n[k] for k in range(3)) > 0 else [0, 2, 1, 0, 3, 2]
            faces.append(((axis, sign), corners, [tuple(n)] * 4, idx))
    return faces


def blog_scene():
    b = Builder()
    colours = {  # cube faces, and the marker on the same axis
        (0, 1): ("px_red", (0.80, 0.05, 0.05)), (0, -1): ("nx_cyan", (0.05, 0.60, 0.70)),
        (1, 1): ("py_green", (0.10, 0.70, 0.10)), (1, -1): ("ny_magenta", (0.70, 0.10, 0.60)),
        (2, 1): ("pz_blue", (0.08, 0.15, 0.80)), (2, -1): ("nz_yellow", (0.85, 0.70, 0.05)),
    }
    materials, index = [], {}
    for key, (name, rgb) in colours.items():
        index[key] = len(materials)
        materials.append(lambert("cube_" + name, rgb))
    white = len(materials); materials.append(lambert("white", (0.8, 0.8, 0.8)))
    light_grey = len(materials); materials.append(lambert("ground_light", (0.6, 0.6, 0.6)))
    dark_grey = len(materials); materials.append(lambert("ground_dark", (0.15, 0.15, 0.15)))
    lamp = len(materials)
    materials.append({"name": "lamp", "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0},
                      "emissiveFactor": [1, 1, 1], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 8.0}}})
    nodes = []
    cube = b.multi_mesh("unit_cube", [(c, n, i, index[k]) for k, c, n, i in box((-0.5, -0.5, -0.5), (0.5, 0.5, 0.5))])
    nodes.append({"name": "unit_cube", "mesh": cube})
    # Axis markers: small spheres 1.4 m out, dropped 0.75 m so that a camera on their axis sees
    # them below the cube instead of in front of it (+Y's is pushed sideways for the same reason).
    p, n, i = uv_sphere(0.14, 32, 16)
    for key, (name, rgb) in colours.items():
        axis, sign = key
        pos = [0.0, -0.75, 0.0]
        pos[axis] = 1.4 * sign
        if axis == 1:
            pos = [0.75, 1.4 * sign, 0.0]
        m = b.mesh("marker_" + name, p, n, i, index[key])
        nodes.append({"name": "marker_" + name, "mesh": m, "translation": pos})
    pp, pn, pi = uv_sphere(0.08, 24, 12)
    pivot = b.mesh("pivot_marker", pp, pn, pi, white)
    nodes.append({"name": "pivot_marker", "mesh": pivot, "translation": [-0.5, 0.0, 0.0]})
    # Checker ground, 2 m tiles, 48 m wide, below every camera position of the blog paths
    # (radius 3): wide enough to reach into the view of a level camera looking out.
    y = -3.25
    parts = {light_grey: ([], [], []), dark_grey: ([], [], [])}
    for gx in range(-12, 12):
        for gz in range(-12, 12):
            mat = light_grey if (gx + gz) % 2 == 0 else dark_grey
            P, N, I = parts[mat]
            base = len(P)
            x0, z0, x1, z1 = 2 * gx, 2 * gz, 2 * gx + 2, 2 * gz + 2
            P += [(x0, y, z0), (x0, y, z1), (x1, y, z1), (x1, y, z0)]
            N += [(0, 1, 0)] * 4
            I += [base, base + 1, base + 2, base, base + 2, base + 3]
    ground = b.multi_mesh("ground_checker", [(P, N, I, m) for m, (P, N, I) in parts.items()])
    nodes.append({"name": "ground_checker", "mesh": ground})
    # A 3 x 3 m lamp 6 m up, facing down (double-sided off: it lights the scene only).
    s = 1.5
    lamp_mesh = b.mesh("ceiling_light", [(-s, 6, -s), (s, 6, -s), (s, 6, s), (-s, 6, s)], [(0, -1, 0)] * 4, [0, 1, 2, 0, 2, 3], lamp)
    nodes.append({"name": "ceiling_light", "mesh": lamp_mesh})
    # A sun from the front-right-above so that no face of the cube is black.
    nodes.append({"name": "sun", "rotation": [-0.3535534, 0.3535534, 0.1464466, 0.8535534],
                  "extensions": {"KHR_lights_punctual": {"light": 0}}})
    lights = [{"type": "directional", "intensity": 2.0, "color": [1.0, 0.97, 0.92], "name": "sun"}]
    # Default camera: the blog's, at (0, 0, 3) looking at the origin.
    nodes.append({"name": "camera", "camera": 0, "translation": [0, 0, 3]})
    cams = [{"type": "perspective", "perspective": {"yfov": math.radians(40.0), "aspectRatio": 4 / 3, "znear": 0.01}}]
    extras = {"units": "metres", "orbit_pivots": [[0, 0, 0], [-0.5, 0, 0]],
              "about": "cube faces: +X red, -X cyan, +Y green, -Y magenta, +Z blue, -Z yellow; "
                       "a marker sphere of the same colour 1.4 m out on each axis"}
    doc = b.gltf(extras, materials, nodes, [{"nodes": list(range(len(nodes)))}], cams,
                 ["KHR_materials_specular", "KHR_materials_emissive_strength", "KHR_lights_punctual"], lights)
    write(os.path.join(ROOT, "blog_scene.gltf"), doc)


if __name__ == "__main__":
    os.makedirs(os.path.join(ROOT, "test"), exist_ok=True)
    furnace_sphere(False)
    furnace_sphere(True)
    furnace_sphere(False, dielectric=True)
    unlit_sphere()
    plane("directional")
    plane("point")
    blog_scene()
