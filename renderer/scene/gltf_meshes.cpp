// glTF meshes: primitives (triangles, strips and fans; POSITION, NORMAL, TANGENT, TEXCOORD_0/1,
// COLOR_0) merged into one Mesh per glTF mesh, flat normals and MikkTSpace tangents generated where
// the file has none, and placed in the scene: baked into world space when placed once, instanced
// when placed several times. A mesh is made in three phases: its primitives planned from the JSON
// (warnings, material checks), processed (the costly part, which the mesh cache of
// scene/mesh_cache.h holds), and finished (name, per-triangle materials, warnings).
#include "scene/gltf_internal.h"

#include "core/hash.h"
#include "scene/mesh_cache.h"
#include "scene/tangents.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <optional>
#include <set>

namespace orbitrace::gltf_detail {

namespace {

// COLOR_0: VEC3 or VEC4 of floats or normalized unsigned bytes / shorts (glTF 2.0 3.7.2.1), as
// linear RGBA (alpha 1 for VEC3).
std::vector<vec4> read_colors(Context& ctx, int accessor, const std::string& where) {
    const auto& accessors = ctx.model.accessors;
    if (accessor >= 0 && size_t(accessor) < accessors.size()) {
        const tinygltf::Accessor& acc = accessors[accessor];
        const int nc = component_count(acc.type);
        if (nc != 3 && nc != 4)
            ctx.fail(idx("accessors", accessor) + "/type", "wrong accessor type for " + where, "VEC3 or VEC4",
                     std::to_string(nc) + " components");
        const bool ok = acc.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                        (acc.normalized && (acc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                                            acc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT));
        if (!ok)
            ctx.fail(idx("accessors", accessor) + "/componentType", "wrong component type for " + where,
                     "5126 (float), or 5121 / 5123 with normalized: true",
                     std::to_string(acc.componentType) + (acc.normalized ? " normalized" : ""));
        std::vector<vec4> out;
        if (nc == 3)
            for (const vec3& c : read_vectors<3>(ctx, accessor, where)) out.emplace_back(c, 1.0f);
        else
            out = read_vectors<4>(ctx, accessor, where);
        return out;
    }
    return read_vectors<4>(ctx, accessor, where);  // names the bad index
}

// The component types glTF allows for geometry attributes, with KHR_mesh_quantization's
// additions (which orbitrace always accepts): POSITION and TEXCOORD_n any 8- or 16-bit integer,
// normalized or not; NORMAL and TANGENT signed normalized 8- or 16-bit; all of them float. The
// node transform dequantizes positions (the extension's point), so nothing else changes.
void check_attribute_type(const Context& ctx, int accessor, const std::string& attribute, const std::string& where) {
    if (accessor < 0 || size_t(accessor) >= ctx.model.accessors.size()) return;  // read_accessor names it
    const tinygltf::Accessor& acc = ctx.model.accessors[accessor];
    const int ct = acc.componentType;
    if (ct == TINYGLTF_COMPONENT_TYPE_FLOAT) return;
    const bool small_int = ct == TINYGLTF_COMPONENT_TYPE_BYTE || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                           ct == TINYGLTF_COMPONENT_TYPE_SHORT || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
    const bool direction = attribute == "NORMAL" || attribute == "TANGENT";
    const bool ok = direction ? acc.normalized && (ct == TINYGLTF_COMPONENT_TYPE_BYTE || ct == TINYGLTF_COMPONENT_TYPE_SHORT)
                              : small_int;
    if (!ok)
        ctx.fail(idx("accessors", accessor) + "/componentType", "component type not allowed for " + where,
                 direction ? "5126 (float), or 5120 / 5122 with normalized: true (KHR_mesh_quantization)"
                           : "5126 (float), or 5120, 5121, 5122, 5123 (KHR_mesh_quantization)",
                 std::to_string(ct) + (acc.normalized ? " normalized" : ""));
}

// Adds a primitive's morph targets, `weights[k]` times target k's displacements, to its POSITION,
// NORMAL and TANGENT (xyz; the handedness w stays): the shape at those weights, as glTF 3.7.2.2
// defines it. Normals and tangents are normalised afterwards as any others.
void apply_morph_targets(const Context& ctx, const tinygltf::Primitive& gp, const std::vector<double>& weights,
                         const std::string& where, std::vector<vec3>& p, std::vector<vec3>& n, std::vector<vec4>& t) {
    for (size_t k = 0; k < gp.targets.size() && k < weights.size(); ++k) {
        if (weights[k] == 0.0) continue;
        const float w = float(weights[k]);
        const std::string twhere = where + "/targets/" + std::to_string(k);
        for (const auto& [name, accessor] : gp.targets[k]) {
            if (name != "POSITION" && name != "NORMAL" && name != "TANGENT") continue;  // e.g. TEXCOORD_0: not morphed
            const std::vector<vec3> d = read_vectors<3>(ctx, accessor, twhere + "/" + name);
            std::vector<vec3>* base = name == "POSITION" ? &p : name == "NORMAL" ? &n : nullptr;
            const size_t count = base ? base->size() : t.size();
            if (count == 0) continue;  // a NORMAL / TANGENT target of a primitive without that attribute
            if (d.size() != count)
                ctx.fail(twhere + "/" + name, "morph target count differs from the attribute's",
                         std::to_string(count) + " elements", std::to_string(d.size()));
            for (size_t i = 0; i < count; ++i) {
                const vec3 moved = (base ? (*base)[i] : vec3(t[i])) + w * d[i];
                if (!all_finite(moved))
                    ctx.fail(twhere + "/" + name, "morph target displacement x weight beyond float range", "|x| <= 3.4e38");
                if (base) (*base)[i] = moved;
                else t[i] = vec4(moved, t[i].w);
            }
        }
    }
}

// What the mesh stage reads of a primitive besides its accessors (phase one of a mesh, cheap,
// from the JSON only; it warns and checks on every load, cached or not).
struct PrimitivePlan {
    bool built = false;        // a triangle primitive with POSITION (others are skipped with a warning)
    uint32_t material = 0;     // the material its triangles take (COLOR_0: the copy that reads it)
    int8_t normal_uv_set = -1;  // TEXCOORD_n its material needs tangents from (MaterialTables::normal_uv_set)
};

std::vector<PrimitivePlan> plan_primitives(Context& ctx, const tinygltf::Mesh& gm, size_t mesh_index,
                                           const MaterialTables& materials) {
    std::vector<PrimitivePlan> plans(gm.primitives.size());
    for (size_t pi = 0; pi < gm.primitives.size(); ++pi) {
        const tinygltf::Primitive& gp = gm.primitives[pi];
        const std::string where = idx("meshes", mesh_index) + "/primitives/" + std::to_string(pi);
        if (gp.mode != TINYGLTF_MODE_TRIANGLES && gp.mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
            gp.mode != TINYGLTF_MODE_TRIANGLE_FAN && gp.mode != -1) {
            ctx.warn_once("points and lines are not rendered (mode " + std::to_string(gp.mode) + " in " + where + ")");
            continue;
        }
        for (const auto& [name, ext] : gp.extensions)
            if (name != "KHR_draco_mesh_compression" && name != "KHR_materials_variants")  // read before this stage
                ctx.warn_once("primitive extension " + name + " is not supported; ignored");
        if (gp.attributes.find("POSITION") == gp.attributes.end()) {
            ctx.warn_once("a primitive without POSITION is skipped (" + where + ")");
            continue;
        }
        for (const char* name : {"POSITION", "NORMAL", "TANGENT", "TEXCOORD_0", "TEXCOORD_1"})
            if (auto it = gp.attributes.find(name); it != gp.attributes.end())
                check_attribute_type(ctx, it->second, name, where + "/attributes/" + name);
        const size_t n_materials = ctx.model.materials.size();
        if (gp.material >= 0 && size_t(gp.material) >= n_materials)
            ctx.fail(where + "/material", "material index out of range",
                     "0.." + std::to_string(int(n_materials) - 1), std::to_string(gp.material));
        PrimitivePlan& plan = plans[pi];
        plan.built = true;
        plan.material = gp.material >= 0 ? uint32_t(gp.material) : materials.default_material;
        if (gp.attributes.count("COLOR_0")) plan.material = materials.vertex_color_material[plan.material];
        plan.normal_uv_set = materials.normal_uv_set[plan.material];
    }
    return plans;
}

// Phase two, what the mesh cache holds: the primitives' accessors read, morphed, flattened,
// normals and tangents made, merged (scene/mesh_cache.h). Reads nothing of the materials but
// `plans`, and warns about nothing (process_mesh's caller does, from the result).
ProcessedMesh process_mesh(Context& ctx, const tinygltf::Mesh& gm, size_t mesh_index, const std::vector<PrimitivePlan>& plans,
                           const std::vector<double>& morph_weights) {
    ProcessedMesh out;
    Mesh& mesh = out.mesh;
    bool any_uv0 = false, any_uv1 = false, any_tangent = false, need_tangents = false, any_color = false;
    int tangent_uv_set = 0;
    struct Prim { std::vector<vec3> p, n; std::vector<vec4> t, c; std::vector<vec2> uv0, uv1; std::vector<uint32_t> idx; uint32_t primitive = 0; };
    std::vector<Prim> prims;
    for (size_t pi = 0; pi < gm.primitives.size(); ++pi) {
        if (!plans[pi].built) continue;
        const tinygltf::Primitive& gp = gm.primitives[pi];
        const std::string where = idx("meshes", mesh_index) + "/primitives/" + std::to_string(pi);
        Prim p;
        p.primitive = uint32_t(pi);
        p.p = read_vectors<3>(ctx, gp.attributes.at("POSITION"), where + "/attributes/POSITION");
        const size_t nv = p.p.size();
        auto attr = [&](const char* name) { auto it = gp.attributes.find(name); return it == gp.attributes.end() ? -1 : it->second; };
        auto check_count = [&](size_t n, const char* name) {
            if (n != nv) ctx.fail(where + "/attributes/" + name, "attribute count differs from POSITION",
                                  std::to_string(nv) + " elements", std::to_string(n));
        };
        if (int a = attr("NORMAL"); a >= 0) { p.n = read_vectors<3>(ctx, a, where + "/attributes/NORMAL"); check_count(p.n.size(), "NORMAL"); }
        if (int a = attr("TANGENT"); a >= 0) { p.t = read_vectors<4>(ctx, a, where + "/attributes/TANGENT"); check_count(p.t.size(), "TANGENT"); }
        if (int a = attr("TEXCOORD_0"); a >= 0) { p.uv0 = read_vectors<2>(ctx, a, where + "/attributes/TEXCOORD_0"); check_count(p.uv0.size(), "TEXCOORD_0"); }
        if (int a = attr("TEXCOORD_1"); a >= 0) { p.uv1 = read_vectors<2>(ctx, a, where + "/attributes/TEXCOORD_1"); check_count(p.uv1.size(), "TEXCOORD_1"); }
        apply_morph_targets(ctx, gp, morph_weights, where, p.p, p.n, p.t);
        if (int a = attr("COLOR_0"); a >= 0) { p.c = read_colors(ctx, a, where + "/attributes/COLOR_0"); check_count(p.c.size(), "COLOR_0"); }

        std::vector<uint32_t> raw;
        if (gp.indices >= 0) {
            if (size_t(gp.indices) < ctx.model.accessors.size()) {
                const int ct = ctx.model.accessors[gp.indices].componentType;
                if (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                    ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
                    ctx.fail(idx("accessors", gp.indices) + "/componentType", "indices must be unsigned integers",
                             "5121, 5123 or 5125", std::to_string(ct));
            }
            for (double v : read_accessor(ctx, gp.indices, 1, where + "/indices")) {
                if (v >= double(nv))
                    ctx.fail(idx("accessors", gp.indices), "vertex index out of range in " + where,
                             "< " + std::to_string(nv), std::to_string(uint64_t(v)));
                raw.push_back(uint32_t(v));
            }
        } else {
            raw.resize(nv);
            for (size_t i = 0; i < nv; ++i) raw[i] = uint32_t(i);
        }
        if (gp.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
            for (size_t i = 2; i < raw.size(); ++i) {
                const bool odd = i % 2;
                p.idx.insert(p.idx.end(), {raw[i - 2 + odd], raw[i - 1 - odd], raw[i]});
            }
        } else if (gp.mode == TINYGLTF_MODE_TRIANGLE_FAN) {
            for (size_t i = 2; i < raw.size(); ++i) p.idx.insert(p.idx.end(), {raw[0], raw[i - 1], raw[i]});
        } else {
            if (raw.size() % 3)
                ctx.fail(where + (gp.indices >= 0 ? "/indices" : "/attributes/POSITION"),
                         "triangle list length is not a multiple of 3", "a multiple of 3", std::to_string(raw.size()));
            p.idx = std::move(raw);
        }
        // Degenerate (zero-area) triangles can never be hit and would give NaN normals: drop them.
        std::vector<uint32_t> kept;
        kept.reserve(p.idx.size());
        for (size_t t = 0; t + 2 < p.idx.size(); t += 3) {
            const vec3 e = glm::cross(p.p[p.idx[t + 1]] - p.p[p.idx[t]], p.p[p.idx[t + 2]] - p.p[p.idx[t]]);
            if (glm::length2(e) > 0.0f) kept.insert(kept.end(), {p.idx[t], p.idx[t + 1], p.idx[t + 2]});
            else ++out.degenerate;
        }
        p.idx = std::move(kept);
        // glTF: without normals, flat shading. Un-index so every triangle gets its face normal.
        if (p.n.empty()) {
            Prim flat;
            flat.primitive = p.primitive;
            for (size_t t = 0; t < p.idx.size(); t += 3) {
                const vec3 a = p.p[p.idx[t]], b = p.p[p.idx[t + 1]], c = p.p[p.idx[t + 2]];
                const vec3 n = glm::normalize(glm::cross(b - a, c - a));
                for (int k = 0; k < 3; ++k) {
                    const uint32_t v = p.idx[t + k];
                    flat.idx.push_back(uint32_t(flat.p.size()));
                    flat.p.push_back(p.p[v]);
                    flat.n.push_back(n);
                    if (!p.t.empty()) flat.t.push_back(p.t[v]);
                    if (!p.uv0.empty()) flat.uv0.push_back(p.uv0[v]);
                    if (!p.uv1.empty()) flat.uv1.push_back(p.uv1[v]);
                    if (!p.c.empty()) flat.c.push_back(p.c[v]);
                }
            }
            p = std::move(flat);
        }
        for (vec3& n : p.n) n = glm::length2(n) > 0.0f ? glm::normalize(n) : vec3(0.0f, 1.0f, 0.0f);
        any_uv0 |= !p.uv0.empty();
        any_uv1 |= !p.uv1.empty();
        any_color |= !p.c.empty();
        any_tangent |= !p.t.empty();
        // glTF: tangents are generated from the texture coordinates the normal texture uses.
        if (plans[pi].normal_uv_set >= 0 && p.t.empty() && !need_tangents) {
            need_tangents = true;
            tangent_uv_set = plans[pi].normal_uv_set;
        }
        prims.push_back(std::move(p));
    }
    for (Prim& p : prims) {
        const uint32_t base = uint32_t(mesh.positions.size());
        const size_t nv = p.p.size();
        mesh.positions.insert(mesh.positions.end(), p.p.begin(), p.p.end());
        mesh.normals.insert(mesh.normals.end(), p.n.begin(), p.n.end());
        if (any_uv0) { p.uv0.resize(nv, vec2(0.0f)); mesh.uv0.insert(mesh.uv0.end(), p.uv0.begin(), p.uv0.end()); }
        if (any_uv1) { p.uv1.resize(nv, vec2(0.0f)); mesh.uv1.insert(mesh.uv1.end(), p.uv1.begin(), p.uv1.end()); }
        if (any_color) { p.c.resize(nv, vec4(1.0f)); mesh.colors.insert(mesh.colors.end(), p.c.begin(), p.c.end()); }
        if (any_tangent && !need_tangents) { p.t.resize(nv, vec4(1, 0, 0, 1)); mesh.tangents.insert(mesh.tangents.end(), p.t.begin(), p.t.end()); }
        for (uint32_t i : p.idx) mesh.indices.push_back(base + i);
        mesh.triangle_primitive.insert(mesh.triangle_primitive.end(), p.idx.size() / 3, p.primitive);
    }
    if (need_tangents) {
        const std::vector<vec2>& uv = tangent_uv_set == 1 ? mesh.uv1 : mesh.uv0;
        if (uv.empty()) out.missing_uv_set = tangent_uv_set;
        else generate_mikktspace_tangents(mesh, uv);
    }
    return out;
}

// Phase three: the mesh's name and materials (which the variant may change), and the warnings
// its processing gave, for a processed or a cached mesh alike.
Mesh finish_mesh(Context& ctx, ProcessedMesh processed, const tinygltf::Mesh& gm, size_t mesh_index,
                 const std::vector<PrimitivePlan>& plans) {
    Mesh mesh = std::move(processed.mesh);
    mesh.name = gm.name.empty() ? "mesh " + std::to_string(mesh_index) : gm.name;
    mesh.triangle_material.resize(mesh.triangle_primitive.size());
    for (size_t t = 0; t < mesh.triangle_primitive.size(); ++t) mesh.triangle_material[t] = plans[mesh.triangle_primitive[t]].material;
    if (processed.degenerate)
        ctx.warn_once(std::to_string(processed.degenerate) + " degenerate (zero-area) triangles dropped from " + mesh.name);
    if (processed.missing_uv_set >= 0)
        ctx.warn_once("a normal map on a mesh without TEXCOORD_" + std::to_string(processed.missing_uv_set) + " is ignored (" +
                      mesh.name + ")");
    return mesh;
}

// ---- Mesh cache keys (scene/mesh_cache.h) -----------------------------------------------------
// A key hashes what process_mesh reads. Computing one never throws: anything the processing
// would refuse, or that the key cannot vouch for, gives no key, and the mesh is processed (and
// reports its error) as without a cache.

constexpr const char* kDracoExtension = "KHR_draco_mesh_compression";

// Which accessors Draco decoding rewrites, and how often anything refers to each accessor: an
// accessor one Draco primitive rewrites and nothing else reads is that primitive's alone, so its
// decoded data is vouched for by the primitive's Draco bytes (and its decoding may be skipped
// when the mesh is cached). Any other use of a rewritten accessor makes its meshes uncacheable.
struct AccessorUse {
    std::vector<int> draco_rewrites;
    std::vector<int> references;
};

AccessorUse accessor_use(const tinygltf::Model& m) {
    AccessorUse use{std::vector<int>(m.accessors.size(), 0), std::vector<int>(m.accessors.size(), 0)};
    auto refer = [&](int a, std::vector<int>& counts) {
        if (a >= 0 && size_t(a) < counts.size()) ++counts[size_t(a)];
    };
    for (const tinygltf::Mesh& gm : m.meshes)
        for (const tinygltf::Primitive& gp : gm.primitives) {
            refer(gp.indices, use.references);
            for (const auto& [name, a] : gp.attributes) refer(a, use.references);
            for (const auto& target : gp.targets)
                for (const auto& [name, a] : target) refer(a, use.references);
            auto ext = gp.extensions.find(kDracoExtension);
            if (ext == gp.extensions.end()) continue;
            refer(gp.indices, use.draco_rewrites);
            if (ext->second.Has("attributes") && ext->second.Get("attributes").IsObject())
                for (const std::string& name : ext->second.Get("attributes").Keys())
                    if (auto it = gp.attributes.find(name); it != gp.attributes.end()) refer(it->second, use.draco_rewrites);
        }
    for (const tinygltf::Animation& anim : m.animations)
        for (const tinygltf::AnimationSampler& s : anim.samplers) {
            refer(s.input, use.references);
            refer(s.output, use.references);
        }
    return use;
}

void add_double(ContentHash& h, double d) {
    uint64_t bits;
    std::memcpy(&bits, &d, sizeof bits);
    h.add(bits);
}

// A JSON value as tinygltf holds it (an extension's object), type and content. The file's JSON
// depth is limited when it is parsed, so the recursion is too.
void add_value(ContentHash& h, const tinygltf::Value& v) {
    h.add(uint64_t(v.Type()));
    if (v.IsBool()) {
        h.add(uint64_t(v.Get<bool>()));
    } else if (v.IsNumber()) {
        add_double(h, v.GetNumberAsDouble());
    } else if (v.IsString()) {
        h.add(std::string_view(v.Get<std::string>()));
    } else if (v.IsArray()) {
        h.add(uint64_t(v.ArrayLen()));
        for (size_t i = 0; i < v.ArrayLen(); ++i) add_value(h, v.Get(int(i)));
    } else if (v.IsObject()) {
        const std::vector<std::string> keys = v.Keys();  // sorted (a std::map)
        h.add(uint64_t(keys.size()));
        for (const std::string& k : keys) {
            h.add(std::string_view(k));
            add_value(h, v.Get(k));
        }
    } else if (v.IsBinary()) {
        const std::vector<unsigned char>& b = v.Get<std::vector<unsigned char>>();
        h.add(std::span<const uint8_t>(b.data(), b.size()));
    }
}

// The bytes `count` elements of `elem` bytes occupy in a bufferView from `byte_offset` (the
// checks of view_data in gltf_accessors.cpp, answering false instead of throwing), and the stride.
bool view_range(const tinygltf::Model& m, int view_index, size_t byte_offset, size_t count, size_t elem,
                std::span<const uint8_t>* out, size_t* stride_out) {
    if (view_index < 0 || size_t(view_index) >= m.bufferViews.size()) return false;
    const tinygltf::BufferView& view = m.bufferViews[size_t(view_index)];
    if (view.buffer < 0 || size_t(view.buffer) >= m.buffers.size()) return false;
    const std::vector<unsigned char>& data = m.buffers[size_t(view.buffer)].data;
    if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset) return false;
    const size_t stride = view.byteStride ? view.byteStride : elem;
    if (stride < elem || byte_offset > view.byteLength) return false;
    size_t length = 0;
    if (count > 0) {
        const size_t avail = view.byteLength - byte_offset;
        if (elem > avail || count - 1 > (avail - elem) / stride) return false;
        length = (count - 1) * stride + elem;
    }
    *out = {data.data() + view.byteOffset + byte_offset, length};
    *stride_out = stride;
    return true;
}

bool add_range(ContentHash& h, const tinygltf::Model& m, int view, size_t byte_offset, size_t count, size_t elem) {
    std::span<const uint8_t> bytes;
    size_t stride = 0;
    if (!view_range(m, view, byte_offset, count, elem, &bytes, &stride)) return false;
    h.add(uint64_t(stride)).add(bytes);
    return true;
}

// Accessor `a` as read_accessor reads it: type, count, normalisation, the bytes of its range and
// its sparse part. `draco`: `a` is rewritten by the Draco primitive being hashed, which hashes
// the data; only its description is added here.
bool add_accessor(ContentHash& h, const tinygltf::Model& m, const AccessorUse& use, int a, bool draco) {
    if (a < 0 || size_t(a) >= m.accessors.size()) return false;
    const tinygltf::Accessor& acc = m.accessors[size_t(a)];
    const int nc = component_count(acc.type);
    const int cs = component_size(acc.componentType);
    if (nc == 0 || cs == 0) return false;
    h.add(uint64_t(acc.componentType)).add(uint64_t(acc.type)).add(uint64_t(acc.count)).add(uint64_t(acc.normalized));
    if (use.draco_rewrites[size_t(a)] > 0)
        return draco && use.draco_rewrites[size_t(a)] == 1 && use.references[size_t(a)] == 1;
    if (acc.bufferView >= 0) {
        if (!add_range(h, m, acc.bufferView, acc.byteOffset, acc.count, size_t(nc) * size_t(cs))) return false;
    } else {
        h.add(~uint64_t(0));  // all zeros
    }
    h.add(uint64_t(acc.sparse.isSparse));
    if (acc.sparse.isSparse) {
        const auto& sp = acc.sparse;
        const int ics = component_size(sp.indices.componentType);
        if (sp.count < 0 || ics == 0) return false;
        h.add(uint64_t(sp.count)).add(uint64_t(sp.indices.componentType));
        if (!add_range(h, m, sp.indices.bufferView, sp.indices.byteOffset, size_t(sp.count), size_t(ics)) ||
            !add_range(h, m, sp.values.bufferView, sp.values.byteOffset, size_t(sp.count), size_t(nc) * size_t(cs)))
            return false;
    }
    return true;
}

std::optional<MeshCacheKey> mesh_cache_key(const tinygltf::Model& m, const AccessorUse& use, const tinygltf::Mesh& gm,
                                           const std::vector<PrimitivePlan>& plans, const std::vector<double>& weights) {
    ContentHash h;
    h.add(uint64_t(gm.primitives.size()));
    for (size_t pi = 0; pi < gm.primitives.size(); ++pi) {
        const tinygltf::Primitive& gp = gm.primitives[pi];
        h.add(uint64_t(plans[pi].built));
        if (!plans[pi].built) continue;
        h.add(uint64_t(int64_t(gp.mode))).add(uint64_t(int64_t(plans[pi].normal_uv_set)));
        std::set<int> rewritten;
        const auto draco = gp.extensions.find(kDracoExtension);
        h.add(uint64_t(draco != gp.extensions.end()));
        if (draco != gp.extensions.end()) {
            const tinygltf::Value& ext = draco->second;
            if (!ext.Has("bufferView") || !ext.Has("attributes") || !ext.Get("attributes").IsObject()) return std::nullopt;
            add_value(h, ext);
            const int view = number_as_int(ext.Get("bufferView"));
            if (view < 0 || size_t(view) >= m.bufferViews.size() ||
                !add_range(h, m, view, 0, m.bufferViews[size_t(view)].byteLength, 1))
                return std::nullopt;
            if (gp.indices >= 0) rewritten.insert(gp.indices);
            for (const std::string& name : ext.Get("attributes").Keys()) {
                auto it = gp.attributes.find(name);
                if (it == gp.attributes.end()) return std::nullopt;
                rewritten.insert(it->second);
            }
        }
        h.add(uint64_t(int64_t(gp.indices)));
        if (gp.indices >= 0 && !add_accessor(h, m, use, gp.indices, rewritten.count(gp.indices) > 0)) return std::nullopt;
        for (const char* name : {"POSITION", "NORMAL", "TANGENT", "TEXCOORD_0", "TEXCOORD_1", "COLOR_0"}) {
            auto it = gp.attributes.find(name);
            h.add(uint64_t(it != gp.attributes.end()));
            if (it != gp.attributes.end() && !add_accessor(h, m, use, it->second, rewritten.count(it->second) > 0))
                return std::nullopt;
        }
        h.add(uint64_t(gp.targets.size()));
        for (const auto& target : gp.targets)
            for (const char* name : {"POSITION", "NORMAL", "TANGENT"}) {
                auto it = target.find(name);
                h.add(uint64_t(it != target.end()));
                if (it != target.end() && !add_accessor(h, m, use, it->second, false)) return std::nullopt;
            }
    }
    h.add(uint64_t(weights.size()));
    for (double w : weights) add_double(h, w);
    return MeshCacheKey{h.value()};
}

// Placements are checked in double before they become float: the world matrix must be finite
// as a float, and the mesh's bounding box, moved to world space, within kMaxCoordinate.
void check_world_transform(const Context& ctx, const dmat4& world, int node) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!fits_float(world[c][r]))
                ctx.fail(idx("nodes", node), "world transform beyond float range (the product of its parents' transforms)",
                         "matrix entries |x| <= 3.4e38", number_text(world[c][r]));
}

std::pair<dvec3, dvec3> object_bounds(const Mesh& mesh) {
    dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (const vec3& p : mesh.positions) {
        lo = glm::min(lo, dvec3(p));
        hi = glm::max(hi, dvec3(p));
    }
    return {lo, hi};
}

void check_extent(const Context& ctx, const std::pair<dvec3, dvec3>& bounds, const dmat4& world, int node) {
    const auto& [lo, hi] = bounds;
    if (!(lo.x <= hi.x)) return;  // no vertices
    // An affine map takes its extremes over a box at the box's corners.
    for (int corner = 0; corner < 8; ++corner) {
        const dvec3 p(corner & 1 ? hi.x : lo.x, corner & 2 ? hi.y : lo.y, corner & 4 ? hi.z : lo.z);
        const dvec3 w(world * dvec4(p, 1.0));
        for (int k = 0; k < 3; ++k)
            if (!(std::abs(w[k]) <= kMaxCoordinate))
                ctx.fail(idx("nodes", node), "mesh placed beyond the scene extent limit", "world coordinates |x| <= 1e15",
                         number_text(w[k]));
    }
}

void bake_transform(Mesh& mesh, const mat4& m) {
    const mat3 linear(m);
    const mat3 nrm = glm::transpose(glm::inverse(linear));
    for (vec3& p : mesh.positions) p = vec3(m * vec4(p, 1.0f));
    for (vec3& n : mesh.normals) n = glm::normalize(nrm * n);
    // A mirroring transform reverses the handedness of the tangent frame: the bitangent (which
    // the transform carries along with the texture) is then -cross(N', T'), so w flips.
    const bool mirrors = glm::determinant(linear) < 0.0f;
    for (vec4& t : mesh.tangents) t = vec4(glm::normalize(linear * vec3(t)), mirrors ? -t.w : t.w);
    // A mirroring transform reverses the winding; swap two corners so front faces stay front.
    if (mirrors)
        for (size_t t = 0; t < mesh.indices.size(); t += 3) std::swap(mesh.indices[t + 1], mesh.indices[t + 2]);
}

}  // namespace

void place_meshes(Context& ctx, tinygltf::Model& model, const std::vector<Placement>& placements,
                  const MaterialTables& materials, const std::filesystem::path& mesh_cache_dir, Scene& scene) {
    // Geometry is identified by its accessors, not its mesh index: files such as
    // MetalRoughSpheresNoTextures give every node its own mesh (for its own material) over the
    // same accessors. Geometry placed once is baked into world space (a one-level BVH is
    // faster); geometry placed several times is stored once and instanced, with a per-placement
    // material table when the materials differ.
    auto geometry_key = [&](int mesh_index) {
        std::vector<int> key;
        for (const tinygltf::Primitive& p : ctx.model.meshes[mesh_index].primitives) {
            key.push_back(p.mode);
            key.push_back(p.indices);
            for (const auto& [name, acc] : p.attributes) {
                key.push_back(int(std::hash<std::string>{}(name) & 0x7fffffff));
                key.push_back(acc);
            }
            key.push_back(-1);
        }
        return key;
    };
    std::vector<std::vector<int>> mesh_keys(ctx.model.meshes.size());
    for (size_t i = 0; i < ctx.model.meshes.size(); ++i) mesh_keys[i] = geometry_key(int(i));
    // A mesh with morph targets has the shape of its placement's weights: the node's `weights`,
    // else the mesh's (glTF 3.7.2.2; animated weights are not played). Those weights are part of
    // the geometry's identity.
    std::vector<std::vector<double>> weights(placements.size());
    std::vector<std::vector<int>> keys(placements.size());
    for (size_t i = 0; i < placements.size(); ++i) {
        const Placement& pl = placements[i];
        const tinygltf::Mesh& gm = ctx.model.meshes[pl.mesh];
        keys[i] = mesh_keys[pl.mesh];
        size_t targets = 0;
        for (const tinygltf::Primitive& gp : gm.primitives) targets = std::max(targets, gp.targets.size());
        if (targets == 0) continue;
        const tinygltf::Node& node = ctx.model.nodes[pl.node];
        const bool from_node = !node.weights.empty();
        weights[i] = from_node ? node.weights : gm.weights;
        const std::string wwhere = from_node ? idx("nodes", pl.node) + "/weights" : idx("meshes", pl.mesh) + "/weights";
        if (!weights[i].empty() && weights[i].size() != targets)
            ctx.fail(wwhere, "one weight per morph target expected", std::to_string(targets) + " weights",
                     std::to_string(weights[i].size()));
        keys[i].push_back(-2);
        for (size_t k = 0; k < weights[i].size(); ++k) {
            if (!fits_float(weights[i][k]))
                ctx.fail(wwhere + "/" + std::to_string(k), "weight beyond float range", "|x| <= 3.4e38", number_text(weights[i][k]));
            uint64_t bits;
            std::memcpy(&bits, &weights[i][k], 8);
            keys[i].push_back(int(bits & 0x7fffffff));
            keys[i].push_back(int(bits >> 31 & 0x7fffffff));
            keys[i].push_back(int(bits >> 62));
        }
    }
    std::map<std::vector<int>, int> geometry_uses;
    for (const std::vector<int>& key : keys) ++geometry_uses[key];
    std::map<std::vector<int>, int> shared_mesh_index;
    std::vector<std::optional<std::pair<dvec3, dvec3>>> shared_bounds;  // by scene mesh index
    auto primitive_materials = [&](int mesh_index) {
        std::vector<uint32_t> out;
        for (const tinygltf::Primitive& p : ctx.model.meshes[mesh_index].primitives) {
            const uint32_t mi = p.material >= 0 && size_t(p.material) < ctx.model.materials.size() ? uint32_t(p.material) : materials.default_material;
            out.push_back(p.attributes.count("COLOR_0") ? materials.vertex_color_material[mi] : mi);
        }
        return out;
    };
    // The placements that make a mesh: each placed once, and the first of each shared geometry.
    // Their primitives are planned (warnings, material checks) and, with a cache, looked up in it;
    // only then is Draco data decoded, and only for meshes that are not all cached.
    std::vector<std::vector<PrimitivePlan>> plans(placements.size());
    std::vector<std::optional<MeshCacheKey>> cache_keys(placements.size());
    std::vector<std::optional<ProcessedMesh>> cached(placements.size());
    std::vector<bool> skip_draco(model.meshes.size(), false);
    {
        const bool caching = !mesh_cache_dir.empty();
        const AccessorUse use = caching ? accessor_use(model) : AccessorUse{};
        std::vector<int> builds(model.meshes.size(), 0), hits(model.meshes.size(), 0);
        std::set<std::vector<int>> seen;
        for (size_t pi = 0; pi < placements.size(); ++pi) {
            const Placement& pl = placements[pi];
            if (geometry_uses[keys[pi]] != 1 && !seen.insert(keys[pi]).second) continue;
            const tinygltf::Mesh& gm = model.meshes[pl.mesh];
            plans[pi] = plan_primitives(ctx, gm, pl.mesh, materials);
            ++builds[pl.mesh];
            if (!caching) continue;
            cache_keys[pi] = mesh_cache_key(model, use, gm, plans[pi], weights[pi]);
            if (!cache_keys[pi]) continue;
            cached[pi] = mesh_cache_load(mesh_cache_dir, *cache_keys[pi]);
            // An entry of this key has this mesh's primitives; checked all the same (it names them).
            if (cached[pi])
                for (uint32_t prim : cached[pi]->mesh.triangle_primitive)
                    if (prim >= plans[pi].size() || !plans[pi][prim].built) {
                        cached[pi].reset();
                        break;
                    }
            if (cached[pi]) ++hits[pl.mesh];
        }
        for (size_t mi = 0; mi < model.meshes.size(); ++mi) skip_draco[mi] = builds[mi] > 0 && hits[mi] == builds[mi];
    }
    decode_draco_compression(ctx, model, skip_draco);
    std::string store_failure;  // the first only: an unwritable folder fails for every mesh
    auto make_mesh = [&](size_t pi) {
        const Placement& pl = placements[pi];
        const tinygltf::Mesh& gm = ctx.model.meshes[pl.mesh];
        if (cached[pi]) return finish_mesh(ctx, std::move(*cached[pi]), gm, pl.mesh, plans[pi]);
        ProcessedMesh processed = process_mesh(ctx, gm, pl.mesh, plans[pi], weights[pi]);
        std::string why;
        if (cache_keys[pi] && !mesh_cache_store(mesh_cache_dir, *cache_keys[pi], processed, &why) && store_failure.empty())
            store_failure = why;
        return finish_mesh(ctx, std::move(processed), gm, pl.mesh, plans[pi]);
    };
    for (size_t pi = 0; pi < placements.size(); ++pi) {
        const Placement& pl = placements[pi];
        Instance inst;
        inst.node_name = ctx.model.nodes[pl.node].name;
        check_world_transform(ctx, pl.world, pl.node);
        const mat4 world(pl.world);
        const std::vector<int>& key = keys[pi];
        if (geometry_uses[key] == 1) {
            Mesh mesh = make_mesh(pi);
            check_extent(ctx, object_bounds(mesh), pl.world, pl.node);
            bake_transform(mesh, world);
            inst.mesh = uint32_t(scene.meshes.size());
            scene.meshes.push_back(std::move(mesh));
        } else {
            auto it = shared_mesh_index.find(key);
            if (it == shared_mesh_index.end()) {
                it = shared_mesh_index.emplace(key, int(scene.meshes.size())).first;
                scene.meshes.push_back(make_mesh(pi));
            }
            inst.mesh = uint32_t(it->second);
            if (shared_bounds.size() <= inst.mesh) shared_bounds.resize(inst.mesh + 1);
            if (!shared_bounds[inst.mesh]) shared_bounds[inst.mesh] = object_bounds(scene.meshes[inst.mesh]);
            check_extent(ctx, *shared_bounds[inst.mesh], pl.world, pl.node);
            inst.world_from_object = world;
            inst.normal_to_world = glm::transpose(glm::inverse(mat3(world)));
            inst.identity = false;
            inst.mirrored = glm::determinant(mat3(world)) < 0.0f;
            inst.primitive_material = primitive_materials(pl.mesh);
        }
        if (scene.meshes[inst.mesh].triangle_count() == 0) continue;
        scene.instances.push_back(inst);
    }
    if (!store_failure.empty()) ctx.warn_once("mesh cache not written (" + store_failure + ")");
    for (const Instance& inst : scene.instances)
        for (const vec3& p : scene.meshes[inst.mesh].positions)
            scene.bounds.extend(inst.identity ? p : vec3(inst.world_from_object * vec4(p, 1.0f)));
}

}  // namespace orbitrace::gltf_detail
