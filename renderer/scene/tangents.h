// Tangent generation by MikkTSpace (Morten Mikkelsen, "Simulation of Wrinkled Surfaces Revisited",
// 2008), the algorithm glTF names for meshes with a normal map and no TANGENT attribute, so a
// normal map baked by Blender, Substance or xNormal is read with the tangent frame it was baked in.
//
// Written from the algorithm's description, not from mikktspace.c; it follows the same steps
// (vertices welded by position + normal + UV, per-triangle tangent spaces, triangles grouped
// around each vertex by edge adjacency and UV orientation, angle-weighted accumulation, the sign
// from the UV area) but is not guaranteed bit-identical with the reference implementation.
//
// Orientation: MikkTSpace works in OpenGL texture space (t up). glTF's V axis points down the
// image while a glTF normal map's green channel points up it, so the generator runs on
// (u, 1 - v); the bitangent glTF defines, cross(normal, tangent.xyz) * tangent.w, then points
// along -dP/dv, towards the top of the texture, as the green channel does.
#pragma once

#include "core/math.h"

#include <cstdint>
#include <span>
#include <vector>

namespace orbitrace {

struct Mesh;

// Tangents of an indexed triangle mesh, one per triangle corner (3 per triangle, in index
// order): xyz unit and perpendicular to the corner's normal, w = +1 or -1 (glTF's bitangent
// sign). `uv` are glTF texture coordinates (origin top-left). Corners sharing a vertex get
// different tangents where the vertex is on a UV seam or a mirroring line.
std::vector<vec4> mikktspace_corner_tangents(std::span<const vec3> positions, std::span<const vec3> normals,
                                             std::span<const vec2> uv, std::span<const uint32_t> indices);

// Fills mesh.tangents by MikkTSpace over `uv` (one of the mesh's UV sets). A vertex whose corners
// get different tangents is split, with every per-vertex attribute copied, so vertex count and
// indices may change (triangles, their order and materials do not).
void generate_mikktspace_tangents(Mesh& mesh, const std::vector<vec2>& uv);

}  // namespace orbitrace
