#include "integrator/light_tree.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace orbitrace {

namespace {

float safe_sqrt(float x) { return std::sqrt(std::max(0.0f, x)); }
float safe_acos(float x) { return std::acos(std::clamp(x, -1.0f, 1.0f)); }

// cos(max(0, a - b)) and sin(max(0, a - b)) from the sines and cosines of angles a, b in [0, pi].
float cos_sub_clamped(float sin_a, float cos_a, float sin_b, float cos_b) {
    return cos_a > cos_b ? 1.0f : cos_a * cos_b + sin_a * sin_b;
}
float sin_sub_clamped(float sin_a, float cos_a, float sin_b, float cos_b) {
    return cos_a > cos_b ? 0.0f : sin_a * cos_b - cos_a * sin_b;
}

// Smallest cone holding both cones (axis a, half-angle acos(cos_a); axis b, acos(cos_b)).
void merge_cones(const vec3& a, float cos_a, const vec3& b, float cos_b, vec3& axis, float& cos_out) {
    if (a == b) {  // emitters facing one way (a floor's, a panel's): no trigonometry
        axis = a;
        cos_out = std::min(cos_a, cos_b);
        return;
    }
    const float theta_a = safe_acos(cos_a), theta_b = safe_acos(cos_b);
    const float theta_d = safe_acos(glm::dot(a, b));
    if (std::min(theta_d + theta_b, kPi) <= theta_a) { axis = a; cos_out = cos_a; return; }
    if (std::min(theta_d + theta_a, kPi) <= theta_b) { axis = b; cos_out = cos_b; return; }
    const float theta_o = 0.5f * (theta_a + theta_d + theta_b);
    if (theta_o >= kPi) { axis = a; cos_out = -1.0f; return; }
    // Turn a towards b by theta_o - theta_a in their common plane.
    const vec3 towards_b = b - glm::dot(a, b) * a;
    const float len = glm::length(towards_b);
    if (!(len > 1e-7f)) { axis = a; cos_out = -1.0f; return; }  // opposite axes: every direction
    const float theta_r = theta_o - theta_a;
    axis = glm::normalize(std::cos(theta_r) * a + std::sin(theta_r) * (towards_b / len));
    cos_out = std::cos(theta_o);
}

// The orientation measure of a cone (Conty Estevez & Kulla 2018, eq. 1): the integral of the
// emission's angular falloff over the sphere, for the build's cost.
float orientation_measure(const LightBounds& b) {
    const float theta_o = safe_acos(b.cos_o), theta_e = safe_acos(b.cos_e);
    const float theta_w = std::min(theta_o + theta_e, kPi);
    const float sin_o = safe_sqrt(1.0f - b.cos_o * b.cos_o);
    return 2.0f * kPi * (1.0f - b.cos_o) +
           0.5f * kPi * (2.0f * theta_w * sin_o - std::cos(theta_o - 2.0f * theta_w) - 2.0f * theta_o * sin_o + b.cos_o);
}

float surface_area(const vec3& lo, const vec3& hi) {
    const vec3 d = hi - lo;
    return 2.0f * (d.x * d.y + d.y * d.z + d.z * d.x);
}

// The build's cost of a node holding the light `b` inside the parent box [lo, hi] split along dim
// (pbrt-v4's BVHLightSampler::EvaluateCost): power x orientation measure x box area, with the
// parent's aspect ratio against splits across its short side. The area of a box that has none (a
// cluster of point lights) is taken as its diagonal's square, so such nodes still compare.
float node_cost(const LightBounds& b, const vec3& lo, const vec3& hi, int dim) {
    const vec3 d = hi - lo;
    const float kr = std::max({d.x, d.y, d.z}) / d[dim];
    const float area = std::max(surface_area(b.lo, b.hi), glm::length2(b.hi - b.lo));
    return b.phi * orientation_measure(b) * kr * area;
}

// Probability of the first child of the interior node whose children are a and b: one function,
// so that sample() and probability() compute exactly the same numbers.
float first_child_probability(const LightCone& a, const LightCone& b, const vec3& p, const vec3& n, bool& none) {
    const float ia = light_importance(a, p, n), ib = light_importance(b, p, n);
    none = !(ia + ib > 0.0f);
    return none ? 0.0f : ia / (ia + ib);
}

// Emitters whose importance is the same function of the point but for phi: the same box, cone
// and sidedness (the two triangles of a quad split along a diagonal have one bounding box).
bool same_bounds_but_power(const LightBounds& a, const LightBounds& b) {
    return a.lo == b.lo && a.hi == b.hi && a.axis == b.axis && a.cos_o == b.cos_o && a.cos_e == b.cos_e &&
           a.two_sided == b.two_sided;
}

constexpr float kOneMinusEpsilon = 0x1.fffffep-1f;
// A node is flat when its emitters' normals lie within 8 degrees of its axis (cos 8 deg =
// 0.990): from far, their cosines towards a point then differ by at most a few per cent, as
// their distances do when the point is more than kFarRatio = 10 radii away (sin theta_b < 0.1).
// Past that the walk costs more than its choice gains (issue 23's courtyard: 3,309 lit
// triangles of one panel, 12 levels of two importances each for nearly equal children).
constexpr float kFlatCone = 0.990f;
constexpr float kFarRatio = 10.0f;
constexpr int kMedianSplitDepth = 30;  // past it every split halves the emitters: depth < 30 + 32

}  // namespace

LightBounds LightBounds::merge(const LightBounds& a, const LightBounds& b) {
    if (!(a.phi > 0.0f)) return b;
    if (!(b.phi > 0.0f)) return a;
    LightBounds m;
    m.lo = glm::min(a.lo, b.lo);
    m.hi = glm::max(a.hi, b.hi);
    merge_cones(a.axis, a.cos_o, b.axis, b.cos_o, m.axis, m.cos_o);
    m.cos_e = std::min(a.cos_e, b.cos_e);
    m.phi = a.phi + b.phi;
    m.two_sided = a.two_sided || b.two_sided;
    return m;
}

// The bound of Conty Estevez & Kulla (pbrt-v4's LightBounds::Importance), with the receiver's
// cosine one-sided: a light wholly below p's horizon gets 0 (the path tracer's next-event
// estimate keeps only directions above the geometric normal it passes).
//   theta_w  angle between the cone's axis and the direction from the box's centre to p
//   theta_b  half-angle the box's bounding sphere subtends at p
//   theta'   = max(0, theta_w - theta_o - theta_b): the smallest angle between an emission
//            normal and a direction to p; 0 importance past theta_e
//   importance = phi cos(theta') / max(d^2, r^2) x cos(max(0, theta_i - theta_b)) at a surface.
LightCone LightCone::of(const LightBounds& b) {
    LightCone c;
    c.centre = 0.5f * (b.lo + b.hi);
    c.radius = 0.5f * glm::length(b.hi - b.lo);
    c.axis = b.axis;
    c.cos_o = b.cos_o;
    c.sin_o = safe_sqrt(1.0f - b.cos_o * b.cos_o);
    c.cos_e = b.cos_e;
    c.phi = b.phi;
    c.two_sided = b.two_sided;
    return c;
}

float light_importance(const LightCone& b, const vec3& p, const vec3& n) {
    const vec3 d = p - b.centre;
    const float d2 = glm::dot(d, d);
    const float r2 = b.radius * b.radius;
    if (!(d2 > r2)) {  // p inside the bounding sphere: every direction is possible
        return std::min(b.phi / std::max(r2, 1e-12f), 1e30f);
    }
    const float inv_d = 1.0f / std::sqrt(d2);
    const vec3 wi = d * inv_d;  // from the light towards p
    float cos_w = glm::dot(b.axis, wi);
    if (b.two_sided) cos_w = std::abs(cos_w);
    const float sin_w = safe_sqrt(1.0f - cos_w * cos_w);
    const float sin_b = std::min(b.radius * inv_d, 1.0f);
    const float cos_b = safe_sqrt(1.0f - sin_b * sin_b);
    const float cos_x = cos_sub_clamped(sin_w, cos_w, b.sin_o, b.cos_o);
    const float sin_x = sin_sub_clamped(sin_w, cos_w, b.sin_o, b.cos_o);
    const float cos_p = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
    if (cos_p <= b.cos_e) return 0.0f;
    float importance = b.phi * cos_p * (inv_d * inv_d);
    if (n != vec3(0.0f)) {
        const float cos_i = -glm::dot(wi, n);  // towards the light
        const float sin_i = safe_sqrt(1.0f - cos_i * cos_i);
        const float cos_pi = cos_sub_clamped(sin_i, cos_i, sin_b, cos_b);
        if (!(cos_pi > 0.0f)) return 0.0f;
        importance *= cos_pi;
    }
    return std::min(importance, 1e30f);
}

void LightTree::build(std::span<const LightBounds> emitters) {
    m_nodes.clear();
    m_depth = 0;
    m_trail.assign(emitters.size(), 0);
    m_in_tree.assign(emitters.size(), 0);
    m_share.assign(emitters.size(), 0.0f);
    m_order.clear();
    m_position.assign(emitters.size(), 0);
    m_prefix.assign(1, 0.0);
    std::vector<Item> items;
    items.reserve(emitters.size());
    for (uint32_t i = 0; i < emitters.size(); ++i)
        if (emitters[i].phi > 0.0f && std::isfinite(emitters[i].phi))
            items.push_back({emitters[i], 0.5f * (emitters[i].lo + emitters[i].hi), i});
    if (items.empty()) return;
    m_nodes.reserve(2 * items.size() - 1);
    build_node(items, 0, 0);
}

// Builds the subtree of `items` (in the order given: the build is deterministic) at m_nodes'
// end and returns its index. Splits as pbrt-v4 does: 12 buckets of the centroids along each axis,
// the split of least summed node_cost; halves at the median where no bucket split exists.
uint32_t LightTree::build_node(std::span<Item> items, int depth, uint64_t trail) {
    const uint32_t index = uint32_t(m_nodes.size());
    m_nodes.emplace_back();
    m_depth = std::max(m_depth, depth);
    const uint32_t first = uint32_t(m_order.size());
    // Leaves append their emitters to m_order; the node's range is known once its subtree is built.
    auto finish = [&](Node node) {
        node.first = first;
        node.count = uint32_t(m_order.size()) - first;
        node.flat = node.bounds.cos_o >= kFlatCone;
        m_nodes[index] = node;
        return index;
    };
    auto append = [&](const Item& it) {
        m_position[it.id] = uint32_t(m_order.size());
        m_order.push_back(it.id);
        m_prefix.push_back(m_prefix.back() + double(it.bounds.phi));
    };
    if (items.size() == 1) {
        append(items[0]);
        Node leaf{LightCone::of(items[0].bounds), items[0].id, true};
        m_trail[items[0].id] = trail;
        m_in_tree[items[0].id] = 1;
        m_share[items[0].id] = 1.0f;
        return finish(leaf);
    }
    if (items.size() == 2 && same_bounds_but_power(items[0].bounds, items[1].bounds)) {
        Node leaf{LightCone::of(LightBounds::merge(items[0].bounds, items[1].bounds)), items[0].id, true};
        leaf.second_emitter = items[1].id;
        leaf.first_share = items[0].bounds.phi / (items[0].bounds.phi + items[1].bounds.phi);
        for (const Item& it : items) {
            append(it);
            m_trail[it.id] = trail;
            m_in_tree[it.id] = 1;
        }
        m_share[items[0].id] = leaf.first_share;
        m_share[items[1].id] = 1.0f - leaf.first_share;
        return finish(leaf);
    }
    // The node's box and centroid box; its whole bounds (cone and all) are the union of any axis's
    // buckets below, merged from the items themselves only where no axis has buckets.
    LightBounds all = items[0].bounds;
    bool all_known = items.size() == 1;
    vec3 c_lo = items[0].centre, c_hi = items[0].centre;
    for (size_t i = 1; i < items.size(); ++i) {
        all.lo = glm::min(all.lo, items[i].bounds.lo);
        all.hi = glm::max(all.hi, items[i].bounds.hi);
        c_lo = glm::min(c_lo, items[i].centre);
        c_hi = glm::max(c_hi, items[i].centre);
    }

    constexpr int kBuckets = 12;
    float best_cost = std::numeric_limits<float>::infinity();
    int best_dim = -1, best_split = -1;
    if (depth < kMedianSplitDepth) {
        for (int dim = 0; dim < 3; ++dim) {
            const float extent = c_hi[dim] - c_lo[dim];
            if (!(extent > 0.0f) || !(all.hi[dim] - all.lo[dim] > 0.0f)) continue;
            std::array<LightBounds, kBuckets> bucket{};
            std::array<bool, kBuckets> used{};
            for (const Item& it : items) {
                const int k = std::min(kBuckets - 1, int(float(kBuckets) * ((it.centre[dim] - c_lo[dim]) / extent)));
                bucket[size_t(k)] = used[size_t(k)] ? LightBounds::merge(bucket[size_t(k)], it.bounds) : it.bounds;
                used[size_t(k)] = true;
            }
            // The bounds of buckets 0..k and k..11, swept once each way (a node's build is then
            // 2 x 12 merges an axis, not 12 x 12: 200k emissive triangles built in a fraction of the time).
            std::array<LightBounds, kBuckets> below{}, above{};
            std::array<bool, kBuckets> any_below{}, any_above{};
            for (int k = 0; k < kBuckets; ++k) {
                const size_t i = size_t(k);
                const bool prev = k > 0 && any_below[i - 1];
                any_below[i] = prev || used[i];
                below[i] = !used[i] ? (prev ? below[i - 1] : LightBounds{}) : prev ? LightBounds::merge(below[i - 1], bucket[i]) : bucket[i];
            }
            for (int k = kBuckets - 1; k >= 0; --k) {
                const size_t i = size_t(k);
                const bool next = k + 1 < kBuckets && any_above[i + 1];
                any_above[i] = next || used[i];
                above[i] = !used[i] ? (next ? above[i + 1] : LightBounds{}) : next ? LightBounds::merge(above[i + 1], bucket[i]) : bucket[i];
            }
            if (!all_known) {
                all = below[kBuckets - 1];
                all_known = true;
            }
            for (int split = 0; split + 1 < kBuckets; ++split) {  // buckets 0..split below, the rest above
                if (!any_below[size_t(split)] || !any_above[size_t(split) + 1]) continue;
                const float cost = node_cost(below[size_t(split)], all.lo, all.hi, dim) + node_cost(above[size_t(split) + 1], all.lo, all.hi, dim);
                if (cost < best_cost) {
                    best_cost = cost;
                    best_dim = dim;
                    best_split = split;
                }
            }
        }
    }
    size_t mid = 0;
    if (best_dim >= 0) {
        const int dim = best_dim;
        const float extent = c_hi[dim] - c_lo[dim];
        const auto below = std::stable_partition(items.begin(), items.end(), [&](const Item& it) {
            return std::min(kBuckets - 1, int(float(kBuckets) * ((it.centre[dim] - c_lo[dim]) / extent))) <= best_split;
        });
        mid = size_t(below - items.begin());
    }
    if (mid == 0 || mid == items.size()) {
        // No bucket split (all centroids in one place, or past kMedianSplitDepth): halve at the
        // median along the widest centroid extent, ties by emitter id.
        const vec3 ext = c_hi - c_lo;
        const int dim = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
        mid = items.size() / 2;
        std::nth_element(items.begin(), items.begin() + std::ptrdiff_t(mid), items.end(), [dim](const Item& a, const Item& b) {
            return a.centre[dim] < b.centre[dim] || (a.centre[dim] == b.centre[dim] && a.id < b.id);
        });
    }
    if (!all_known)
        for (size_t i = 1; i < items.size(); ++i) all = LightBounds::merge(all, items[i].bounds);
    build_node(items.subspan(0, mid), depth + 1, trail);
    const uint32_t second = build_node(items.subspan(mid), depth + 1, trail | (uint64_t(1) << depth));
    return finish(Node{LightCone::of(all), second, false});
}

bool LightTree::far_flat(const Node& at, const vec3& p) const {
    if (!at.flat || at.leaf) return false;
    const vec3 d = p - at.bounds.centre;
    const float r = kFarRatio * at.bounds.radius;
    return glm::dot(d, d) > r * r;
}

uint32_t LightTree::cluster_pick(const Node& at, float u) const {
    const double lo = m_prefix[at.first], hi = m_prefix[at.first + at.count];
    const double target = lo + double(u) * (hi - lo);
    // The first k in the range with prefix[k + 1] > target.
    const auto begin = m_prefix.begin() + std::ptrdiff_t(at.first) + 1, end = m_prefix.begin() + std::ptrdiff_t(at.first + at.count);
    return at.first + uint32_t(std::upper_bound(begin, end, target) - begin);
}

float LightTree::cluster_share(const Node& at, uint32_t k) const {
    const double lo = m_prefix[at.first], hi = m_prefix[at.first + at.count];
    return float((m_prefix[k + 1] - m_prefix[k]) / (hi - lo));
}

// A tree that is one leaf (one emitter, or one quad) needs no importance at all: its choice is
// the same for every point, and a point it cannot light fails the light sample's own tests.
bool LightTree::sample(const vec3& p, const vec3& n, float u, uint32_t& emitter, float& probability) const {
    if (m_nodes.empty()) return false;
    uint32_t node = 0;
    float pmf = 1.0f;
    // The emitter of leaf `at`, with u (rescaled by the choices above) between a pair's two.
    auto in_leaf = [&](const Node& at) {
        const bool second = at.second_emitter != UINT32_MAX && !(u < at.first_share);
        emitter = second ? at.second_emitter : at.index;
        probability = pmf * (second ? 1.0f - at.first_share : at.first_share);
        return probability > 0.0f;
    };
    if (m_nodes[0].leaf) return in_leaf(m_nodes[0]);
    for (;;) {
        const Node& at = m_nodes[node];
        if (far_flat(at, p)) {
            const uint32_t k = cluster_pick(at, u);
            emitter = m_order[k];
            probability = pmf * cluster_share(at, k);
            return probability > 0.0f;
        }
        bool none = false;
        const float pa = first_child_probability(m_nodes[node + 1].bounds, m_nodes[at.index].bounds, p, n, none);
        if (none) return false;
        if (u < pa) {
            u = std::min(u / pa, kOneMinusEpsilon);
            pmf *= pa;
            node = node + 1;
        } else {
            u = std::min((u - pa) / (1.0f - pa), kOneMinusEpsilon);
            pmf *= 1.0f - pa;
            node = at.index;
        }
        if (m_nodes[node].leaf) return in_leaf(m_nodes[node]);
    }
}

float LightTree::probability(const vec3& p, const vec3& n, uint32_t emitter) const {
    if (emitter >= m_in_tree.size() || !m_in_tree[emitter]) return 0.0f;
    if (m_nodes[0].leaf) return m_share[emitter];
    uint64_t trail = m_trail[emitter];
    uint32_t node = 0;
    float pmf = 1.0f;
    for (;;) {
        const Node& at = m_nodes[node];
        if (far_flat(at, p)) return pmf * cluster_share(at, m_position[emitter]);
        bool none = false;
        const float pa = first_child_probability(m_nodes[node + 1].bounds, m_nodes[at.index].bounds, p, n, none);
        if (none) return 0.0f;
        if (trail & 1u) {
            pmf *= 1.0f - pa;
            node = at.index;
        } else {
            pmf *= pa;
            node = node + 1;
        }
        trail >>= 1;
        if (m_nodes[node].leaf) return pmf * m_share[emitter];
    }
}

}  // namespace orbitrace
