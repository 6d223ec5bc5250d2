#include "scene/scene.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace orbitrace {

namespace {

// Finds the key interval containing t: times[k] <= t < times[k+1]; clamps outside the keys.
size_t key_interval(const std::vector<double>& times, double t, double* u) {
    if (times.size() < 2 || t <= times.front()) { *u = 0.0; return 0; }
    if (t >= times.back()) { *u = 1.0; return times.size() - 2; }
    const size_t k = size_t(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
    *u = (t - times[k]) / (times[k + 1] - times[k]);
    return k;
}

dvec4 sample_channel(const AnimationChannel& ch, double t) {
    using I = AnimationChannel::Interpolation;
    const bool rot = ch.target == AnimationChannel::Target::rotation;
    const bool cubic = ch.interpolation == I::cubic_spline;
    auto value = [&](size_t k) { return cubic ? ch.values[3 * k + 1] : ch.values[k]; };
    if (ch.times.size() == 1) return value(0);
    double u = 0.0;
    const size_t k = key_interval(ch.times, t, &u);
    if (t <= ch.times.front()) return value(0);
    if (t >= ch.times.back()) return value(ch.times.size() - 1);
    if (ch.interpolation == I::step) return value(k);
    if (ch.interpolation == I::linear) {
        if (rot) {
            // glTF: LINEAR rotations are spherical linear interpolation (shortest arc).
            const dvec4 a = value(k), b = value(k + 1);
            const dquat q = glm::slerp(quat_from_xyzw({a.x, a.y, a.z, a.w}), quat_from_xyzw({b.x, b.y, b.z, b.w}), u);
            return dvec4(q.x, q.y, q.z, q.w);
        }
        return glm::mix(value(k), value(k + 1), u);
    }
    // CUBICSPLINE (glTF 2.0 Appendix C): Hermite with tangents scaled by the key interval.
    const double dt = ch.times[k + 1] - ch.times[k];
    const double u2 = u * u, u3 = u2 * u;
    const dvec4 p0 = ch.values[3 * k + 1], m0 = ch.values[3 * k + 2] * dt;
    const dvec4 p1 = ch.values[3 * (k + 1) + 1], m1 = ch.values[3 * (k + 1)] * dt;
    dvec4 v = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * m1;
    if (rot) v = glm::normalize(v);
    return v;
}

}  // namespace

dmat4 SceneNode::local_at(double t) const {
    if (has_matrix && channels.empty()) return matrix;
    dvec3 tr = translation, sc = scale;
    dquat r = rotation;
    for (const AnimationChannel& ch : channels) {
        const dvec4 v = sample_channel(ch, t);
        switch (ch.target) {
            case AnimationChannel::Target::translation: tr = dvec3(v); break;
            case AnimationChannel::Target::scale: sc = dvec3(v); break;
            case AnimationChannel::Target::rotation: r = glm::normalize(quat_from_xyzw({v.x, v.y, v.z, v.w})); break;
        }
    }
    dmat4 m = dmat4(glm::mat3_cast(r));
    m[0] *= sc.x;
    m[1] *= sc.y;
    m[2] *= sc.z;
    m[3] = dvec4(tr, 1.0);
    return m;
}

dmat4 Scene::node_world_at(int32_t node, double t) const {
    dmat4 m(1.0);
    for (int32_t n = node; n >= 0; n = nodes[n].parent) m = nodes[n].local_at(t) * m;
    return m;
}

std::pair<double, double> Scene::node_animation_span(int32_t node) const {
    double lo = std::numeric_limits<double>::max(), hi = -lo;
    for (int32_t n = node; n >= 0; n = nodes[n].parent)
        for (const AnimationChannel& ch : nodes[n].channels)
            if (!ch.times.empty()) {
                lo = std::min(lo, ch.times.front());
                hi = std::max(hi, ch.times.back());
            }
    return lo > hi ? std::pair{0.0, 0.0} : std::pair{lo, hi};
}

int32_t Scene::find_node(const std::string& name) const {
    for (size_t i = 0; i < nodes.size(); ++i)
        if (nodes[i].name == name) return int32_t(i);
    return -1;
}

size_t Scene::stored_triangle_count() const {
    size_t n = 0;
    for (const Mesh& m : meshes) n += m.triangle_count();
    return n;
}

size_t Scene::memory_bytes() const {
    auto bytes = [](const auto& v) { return v.size() * sizeof(v[0]); };
    size_t n = 0;
    for (const Mesh& m : meshes)
        n += bytes(m.positions) + bytes(m.normals) + bytes(m.tangents) + bytes(m.uv0) + bytes(m.uv1) + bytes(m.colors) +
             bytes(m.indices) + bytes(m.triangle_material) + bytes(m.triangle_primitive);
    std::set<const void*> counted;  // textures made from one image share its texels
    for (const Texture& t : textures)
        if (counted.insert(t.storage()).second) n += t.texel_bytes();
    for (const Texture& t : textures)  // and an image's MIP chains (one for sRGB colour, one for data)
        if (t.mips && counted.insert(t.mips.get()).second) n += t.mips->bytes;
    for (const Instance& i : instances) n += sizeof(Instance) + bytes(i.primitive_material);
    return n;
}

size_t Scene::rendered_triangle_count() const {
    size_t n = 0;
    for (const Instance& inst : instances) n += meshes[inst.mesh].triangle_count();
    return n;
}

}  // namespace orbitrace
