// A light BVH ("light tree") for choosing one of many emitters per shading point, as pbrt-v4's
// BVHLightSampler and Cycles's light tree do (Conty Estevez & Kulla 2018, "Importance sampling of
// many lights with adaptive tree splitting", without the splitting): every node bounds its
// emitters by a box, a cone of emission directions and their summed power; a traversal from the
// root goes to either child with probability proportional to that child's importance for the
// point and its normal (an upper bound of the irradiance its emitters can give there), so near,
// bright, facing emitters are chosen far more often than they would be by power alone. The
// probability of an emitter is the product of the choices on its way down, recomputed from the
// emitter's bit trail (its path from the root), so a BSDF-sampled hit on an emitter gets exactly
// the probability with which sample() would have chosen it (MIS).
#pragma once

#include "core/math.h"

#include <cstdint>
#include <span>
#include <vector>

namespace orbitrace {

// What a tree node (or one emitter) knows about the light it can send.
struct LightBounds {
    vec3 lo{0.0f}, hi{0.0f};  // box around the emitting points (a point light: lo = hi)
    vec3 axis{0.0f, 0.0f, 1.0f};  // unit axis of the cone of emission normals / directions
    float cos_o = 1.0f;  // cosine of the cone's half-angle theta_o (1: one direction, -1: all)
    float cos_e = 0.0f;  // cosine of the spread theta_e beyond each normal (0: a Lambertian hemisphere)
    // Power-like weight: the importance is phi cos / distance^2, an irradiance, so phi is radiance
    // x area for an emitting triangle (one side), intensity for point and spot lights.
    float phi = 0.0f;
    bool two_sided = false;  // emits on both sides of each normal in the cone

    // Union of the two, as a node's bounds over its children's.
    static LightBounds merge(const LightBounds& a, const LightBounds& b);
};

// LightBounds as the traversal reads them: the box as its bounding sphere, the cone's sine ready.
struct LightCone {
    vec3 centre{0.0f};
    float radius = 0.0f;
    vec3 axis{0.0f, 0.0f, 1.0f};
    float cos_o = 1.0f, sin_o = 0.0f, cos_e = 0.0f, phi = 0.0f;
    bool two_sided = false;
    static LightCone of(const LightBounds& b);
};

// Importance of the light in `b` for a point p with unit normal n (a zero n: no cosine at the
// receiver, e.g. a transmitting surface): zero only where none of its emitting points can light p
// (behind every normal, outside every cone, below the receiver's horizon), so that choosing by it
// never misses light.
float light_importance(const LightCone& b, const vec3& p, const vec3& n);
inline float light_importance(const LightBounds& b, const vec3& p, const vec3& n) { return light_importance(LightCone::of(b), p, n); }

class LightTree {
public:
    // The emitters' bounds, indexed by emitter id (0..n-1); emitters with phi <= 0 are left out
    // (never chosen, probability 0).
    void build(std::span<const LightBounds> emitters);

    bool empty() const { return m_nodes.empty(); }
    size_t node_count() const { return m_nodes.size(); }
    int depth() const { return m_depth; }

    // Chooses an emitter for p and n with one number u in [0, 1): its id and probability. False
    // when no emitter can light p.
    bool sample(const vec3& p, const vec3& n, float u, uint32_t& emitter, float& probability) const;
    // The probability with which sample() chooses `emitter` for p and n (0 when it cannot).
    float probability(const vec3& p, const vec3& n, uint32_t emitter) const;

private:
    struct Node {
        LightCone bounds;
        // Interior: the second child's index (the first child is the next node). Leaf: the emitter id.
        uint32_t index = 0;
        bool leaf = false;
        // A leaf of two emitters with the same box and cone (the two triangles of a quad), whose
        // importances for any point are in proportion to their phi: the second's id, and the
        // first's share phi_a / (phi_a + phi_b). Choosing between them needs no importance.
        uint32_t second_emitter = UINT32_MAX;
        float first_share = 1.0f;
        // The node's emitters are m_order[first, first + count) (every node's, leaves' too).
        // `flat`: they face one way (a cone of at most kFlatCone); seen from far (a point
        // whose distance to the node is more than kFarRatio x its radius) their importances
        // differ by little, and the walk stops there and chooses among them by phi (cluster()).
        uint32_t first = 0, count = 0;
        bool flat = false;
    };
    // The stop rule, one function for sample() and probability().
    bool far_flat(const Node& at, const vec3& p) const;
    // Position k in m_order chosen in the node's range by phi with u, and its share.
    uint32_t cluster_pick(const Node& at, float u) const;
    float cluster_share(const Node& at, uint32_t k) const;
    struct Item {
        LightBounds bounds;
        vec3 centre;
        uint32_t id;
    };
    uint32_t build_node(std::span<Item> items, int depth, uint64_t trail);

    std::vector<Node> m_nodes;  // m_nodes[0] is the root
    // Per emitter id: bit d set = the second child at depth d on the way down from the root.
    // Depth is kept below 64 (build_node splits at the median past depth 30).
    std::vector<uint64_t> m_trail;
    std::vector<uint8_t> m_in_tree;  // per emitter id: 1 when it has a leaf
    std::vector<float> m_share;      // per emitter id: its share of its leaf (Node::first_share or 1 - it)
    std::vector<uint32_t> m_order;   // emitter ids in the order of the leaves (depth first)
    std::vector<uint32_t> m_position;  // per emitter id: its index in m_order
    std::vector<double> m_prefix;    // m_prefix[k] = the phi of m_order[0, k)
    int m_depth = 0;
};

}  // namespace orbitrace
