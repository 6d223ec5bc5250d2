#include "scene/tangents.h"

#include "scene/scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_map>

namespace orbitrace {

namespace {

bool not_zero(float x) { return std::abs(x) > std::numeric_limits<float>::min(); }

vec3 normalize_or_keep(const vec3& v) {
    const float len = glm::length(v);
    return not_zero(len) ? v / len : v;
}

vec3 project_on_plane(const vec3& v, const vec3& n) { return v - n * glm::dot(n, v); }

uint32_t bits(float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return f == 0.0f ? 0u : u;  // -0 and +0 weld
}

// Vertices welded by exact position, normal and UV (MikkTSpace treats equal vertices with
// different indices as one, so a mesh split at hard edges of another attribute still gets
// smooth tangents across them). Returns, per vertex, the first vertex with the same values.
std::vector<uint32_t> weld(std::span<const vec3> p, std::span<const vec3> n, std::span<const vec2> uv) {
    struct Key {
        uint32_t v[8];
        bool operator==(const Key& o) const { return std::memcmp(v, o.v, sizeof v) == 0; }
    };
    struct Hash {
        size_t operator()(const Key& k) const {
            uint64_t h = 1469598103934665603ull;
            for (uint32_t x : k.v) h = (h ^ x) * 1099511628211ull;
            return size_t(h ^ (h >> 29));
        }
    };
    std::unordered_map<Key, uint32_t, Hash> first;
    first.reserve(p.size());
    std::vector<uint32_t> out(p.size());
    for (size_t i = 0; i < p.size(); ++i) {
        const Key k{{bits(p[i].x), bits(p[i].y), bits(p[i].z), bits(n[i].x), bits(n[i].y), bits(n[i].z), bits(uv[i].x),
                     bits(uv[i].y)}};
        out[i] = first.emplace(k, uint32_t(i)).first->second;
    }
    return out;
}

struct TriangleSpace {
    vec3 os{0.0f};  // unit dP/ds (0 when the UVs give none)
    vec3 ot{0.0f};  // unit dP/dt
    bool orient_preserving = false;  // UV area (in s, t) > 0
    bool group_with_any = false;     // no UV derivative: takes the orientation of the first group to reach it
    bool degenerate = false;         // zero area in space: no tangent of its own
};

}  // namespace

std::vector<vec4> mikktspace_corner_tangents(std::span<const vec3> positions, std::span<const vec3> normals,
                                             std::span<const vec2> uv, std::span<const uint32_t> indices) {
    const size_t nt = indices.size() / 3;
    const std::vector<uint32_t> welded = weld(positions, normals, uv);
    auto w = [&](size_t corner) { return welded[indices[corner]]; };

    // Per-triangle tangent space: the UV-gradient directions of the position, in (s, t) = (u, 1 - v).
    std::vector<TriangleSpace> tri(nt);
    for (size_t t = 0; t < nt; ++t) {
        const vec3 p0 = positions[indices[3 * t]], p1 = positions[indices[3 * t + 1]], p2 = positions[indices[3 * t + 2]];
        const vec2 q0 = uv[indices[3 * t]], q1 = uv[indices[3 * t + 1]], q2 = uv[indices[3 * t + 2]];
        const vec2 t21(q1.x - q0.x, -(q1.y - q0.y)), t31(q2.x - q0.x, -(q2.y - q0.y));  // t = 1 - v
        const vec3 d1 = p1 - p0, d2 = p2 - p0;
        TriangleSpace& ts = tri[t];
        ts.degenerate = !(glm::length2(glm::cross(d1, d2)) > 0.0f);
        const float area2 = t21.x * t31.y - t21.y * t31.x;  // twice the signed UV area
        ts.orient_preserving = area2 > 0.0f;
        vec3 os = t31.y * d1 - t21.y * d2;   // area2 * dP/ds
        vec3 ot = -t31.x * d1 + t21.x * d2;  // area2 * dP/dt
        bool usable = false;
        if (not_zero(area2)) {
            const float sign = ts.orient_preserving ? 1.0f : -1.0f;
            const float ls = glm::length(os), lt = glm::length(ot);
            if (not_zero(ls)) os *= sign / ls;
            if (not_zero(lt)) ot *= sign / lt;
            usable = not_zero(ls) && not_zero(lt);
            ts.os = os;
            ts.ot = ot;
        }
        ts.group_with_any = !usable;
    }

    // Edge adjacency over welded vertices: the neighbour across corner c's edge (c -> c+1) is the
    // triangle holding the same edge the other way round (consistent winding), or none.
    constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
    auto next = [](size_t c) { return c - c % 3 + (c % 3 + 1) % 3; };
    auto prev = [](size_t c) { return c - c % 3 + (c % 3 + 2) % 3; };
    // Edges sorted by their welded end points; within one edge, a corner's neighbour is the first
    // corner running the other way (O(n log n) however many triangles share an edge).
    struct Edge {
        uint32_t lo, hi, corner;
    };
    std::vector<Edge> edges;
    edges.reserve(3 * nt);
    for (size_t c = 0; c < 3 * nt; ++c) {
        if (tri[c / 3].degenerate) continue;
        const uint32_t a = w(c), b = w(next(c));
        edges.push_back({std::min(a, b), std::max(a, b), uint32_t(c)});
    }
    std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) {
        return x.lo != y.lo ? x.lo < y.lo : x.hi != y.hi ? x.hi < y.hi : x.corner < y.corner;
    });
    std::vector<uint32_t> neighbour(3 * nt, kNone);  // triangle across edge (c, c+1)
    for (size_t i = 0; i < edges.size();) {
        size_t j = i;
        uint32_t first_up = kNone, first_down = kNone;  // first corners running lo -> hi and hi -> lo
        for (; j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi; ++j) {
            uint32_t& first = w(edges[j].corner) == edges[j].lo ? first_up : first_down;
            if (first == kNone) first = edges[j].corner;
        }
        for (size_t k = i; k < j; ++k) {
            const uint32_t c = edges[k].corner;
            const uint32_t other = w(c) == edges[k].lo ? first_down : first_up;
            if (other != kNone && other / 3 != c / 3) neighbour[c] = other / 3;
        }
        i = j;
    }

    // Groups: around each vertex, the fan of triangles connected through edges at that vertex
    // that agree on UV orientation. Triangles are seeded in order, as MikkTSpace does.
    std::vector<uint32_t> group_of(3 * nt, kNone);
    std::vector<bool> group_orient;
    std::vector<uint32_t> stack;
    auto corner_of = [&](uint32_t t, uint32_t v) -> uint32_t {
        for (uint32_t k = 0; k < 3; ++k)
            if (w(3 * t + k) == v) return 3 * t + k;
        return kNone;
    };
    for (size_t c0 = 0; c0 < 3 * nt; ++c0) {
        if (group_of[c0] != kNone || tri[c0 / 3].degenerate) continue;
        const uint32_t g = uint32_t(group_orient.size());
        const bool orient = tri[c0 / 3].orient_preserving;
        group_orient.push_back(orient);
        const uint32_t v = w(c0);
        group_of[c0] = g;
        stack.assign(1, uint32_t(c0));
        while (!stack.empty()) {
            const uint32_t c = stack.back();
            stack.pop_back();
            // The two edges at this corner: (c, c+1) and (c-1, c).
            for (uint32_t nb : {neighbour[c], neighbour[prev(c)]}) {
                if (nb == kNone) continue;
                const uint32_t nc = corner_of(nb, v);
                if (nc == kNone || group_of[nc] != kNone) continue;
                TriangleSpace& ts = tri[nb];
                if (ts.group_with_any && group_of[3 * nb] == kNone && group_of[3 * nb + 1] == kNone &&
                    group_of[3 * nb + 2] == kNone)
                    ts.orient_preserving = orient;  // the first group to reach it decides
                if (ts.orient_preserving != orient) continue;
                group_of[nc] = g;
                stack.push_back(nc);
            }
        }
    }

    // Each group's tangent: its triangles' dP/ds, projected into the vertex's tangent plane and
    // weighted by the triangle's angle at the vertex.
    std::vector<vec3> group_os(group_orient.size(), vec3(0.0f));
    for (size_t c = 0; c < 3 * nt; ++c) {
        if (group_of[c] == kNone) continue;
        const vec3 n = normals[indices[c]];
        const vec3 os = normalize_or_keep(project_on_plane(tri[c / 3].os, n));
        const vec3 p = positions[indices[c]];
        const vec3 e1 = normalize_or_keep(project_on_plane(positions[indices[prev(c)]] - p, n));
        const vec3 e2 = normalize_or_keep(project_on_plane(positions[indices[next(c)]] - p, n));
        const float angle = std::acos(std::clamp(glm::dot(e1, e2), -1.0f, 1.0f));
        group_os[group_of[c]] += angle * os;
    }

    std::vector<vec4> out(3 * nt);
    for (size_t c = 0; c < 3 * nt; ++c) {
        const vec3 n = normals[indices[c]];
        const uint32_t g = group_of[c];
        vec3 t = g == kNone ? vec3(0.0f) : project_on_plane(group_os[g], n);
        const bool sign = g == kNone ? true : bool(group_orient[g]);
        if (!(glm::length2(t) > 1e-20f)) t = Frame::from_normal(n).t;  // no UV gradient at all
        out[c] = vec4(glm::normalize(t), sign ? 1.0f : -1.0f);
    }
    // Corners of degenerate triangles take the tangent another corner of their vertex got.
    std::vector<uint32_t> donor(positions.size(), kNone);
    for (size_t c = 0; c < 3 * nt; ++c)
        if (group_of[c] != kNone && donor[w(c)] == kNone) donor[w(c)] = uint32_t(c);
    for (size_t c = 0; c < 3 * nt; ++c)
        if (group_of[c] == kNone && donor[w(c)] != kNone) out[c] = out[donor[w(c)]];
    return out;
}

void generate_mikktspace_tangents(Mesh& mesh, const std::vector<vec2>& uv) {
    const std::vector<vec4> corner = mikktspace_corner_tangents(mesh.positions, mesh.normals, uv, mesh.indices);
    const size_t nv = mesh.positions.size();
    mesh.tangents.assign(nv, vec4(0.0f));
    std::vector<bool> set(nv, false);
    // Vertices whose corners disagree are split, one copy per further tangent.
    std::vector<uint32_t> copy_of;  // per new vertex, the original it copies
    std::unordered_map<uint32_t, std::vector<uint32_t>> extra;  // original -> its copies
    for (size_t c = 0; c < corner.size(); ++c) {
        const uint32_t v = mesh.indices[c];
        if (!set[v]) {
            set[v] = true;
            mesh.tangents[v] = corner[c];
            continue;
        }
        if (mesh.tangents[v] == corner[c]) continue;
        uint32_t found = std::numeric_limits<uint32_t>::max();
        auto& copies = extra[v];
        for (uint32_t k : copies)
            if (mesh.tangents[k] == corner[c]) found = k;
        if (found == std::numeric_limits<uint32_t>::max()) {
            found = uint32_t(mesh.tangents.size());
            mesh.tangents.push_back(corner[c]);
            copy_of.push_back(v);
            copies.push_back(found);
        }
        mesh.indices[c] = found;
    }
    if (copy_of.empty()) return;
    auto duplicate = [&](auto& attr) {
        if (attr.empty()) return;
        attr.reserve(attr.size() + copy_of.size());
        for (uint32_t v : copy_of) attr.push_back(attr[v]);
    };
    duplicate(mesh.positions);
    duplicate(mesh.normals);
    duplicate(mesh.uv0);
    duplicate(mesh.uv1);
    duplicate(mesh.colors);
}

}  // namespace orbitrace
