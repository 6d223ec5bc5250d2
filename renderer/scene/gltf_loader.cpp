// glTF 2.0 -> Scene. tinygltf parses the JSON / GLB container and resolves buffers (through our
// file callbacks: the scene's folder only); everything glTF-specific (accessors, node hierarchy,
// materials, extensions) is interpreted here, with every index and byte range checked, so a
// malformed or hostile file gives an InputError rather than a crash. Limits: README "Input limits".
#include "scene/gltf_loader.h"

#include "camera/json_input.h"
#include "core/error.h"
#include "core/hash.h"
#include "imageio/image.h"
#include "imageio/texture_image.h"
#include "scene/gltf_material_extensions.h"
#include "scene/tangents.h"

#include <tiny_gltf.h>
#include <tbb/parallel_for.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cfloat>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string_view>

namespace orbitrace {

namespace {

namespace fs = std::filesystem;

// Extensions orbitrace interprets. Any other extension gets one warning when used, and an error
// when required (the file says it cannot be rendered correctly without it).
const std::set<std::string> kSupportedExtensions = {
    "KHR_materials_specular", "KHR_materials_emissive_strength", "KHR_materials_ior",
    "KHR_materials_unlit", "KHR_texture_transform", "KHR_lights_punctual",
    "KHR_materials_transmission", "KHR_materials_volume", "KHR_materials_clearcoat", "KHR_materials_sheen",
};

struct Context {
    const tinygltf::Model& model;
    std::string file;  // for messages
    std::function<void(const std::string&)> warn;
    std::set<std::string> warned;

    void warn_once(const std::string& msg) {
        if (warned.insert(msg).second) warn(file + ": " + msg);
    }
    [[noreturn]] void fail(const std::string& where, const std::string& what,
                           const std::string& expected = {}, const std::string& found = {}) const {
        throw input_error(file + ":" + where, what, expected, found);
    }
};

std::string idx(const char* kind, size_t i) {
    std::string s = "/";  // built piecewise: GCC 12 warns falsely (-Wrestrict) on "/" + string
    s += kind;
    s += '/';
    s += std::to_string(i);
    return s;
}

// tinygltf's GetNumberAsInt casts a double to int unchecked (undefined for 1e30); values that are
// not numbers or do not fit an int read as -1, which every caller rejects as out of range.
int number_as_int(const tinygltf::Value& v) {
    if (!v.IsNumber()) return -1;
    const double d = v.GetNumberAsDouble();
    return d >= -2147483648.0 && d <= 2147483647.0 && d == std::floor(d) ? int(d) : -1;
}

// Geometry, lights and cameras are float from here on: a double such as 1e39 becomes Inf, and
// Embree asserts on Inf or on coordinates so large that their squares overflow. World-space
// coordinates are therefore limited to 1e15 (a light year is 9.5e15 m).
constexpr double kMaxCoordinate = 1e15;

bool fits_float(double x) { return std::abs(x) <= double(FLT_MAX); }

std::string number_text(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", x);
    return buf;
}

std::string describe_value(const tinygltf::Value& v) {
    return v.IsNumber() ? std::to_string(v.GetNumberAsDouble()) : std::string("a non-number");
}

// ---- Accessors --------------------------------------------------------------------------------

int component_count(int type) {
    switch (type) {
        case TINYGLTF_TYPE_SCALAR: return 1;
        case TINYGLTF_TYPE_VEC2: return 2;
        case TINYGLTF_TYPE_VEC3: return 3;
        case TINYGLTF_TYPE_VEC4: return 4;
        case TINYGLTF_TYPE_MAT2: return 4;
        case TINYGLTF_TYPE_MAT3: return 9;
        case TINYGLTF_TYPE_MAT4: return 16;
        default: return 0;
    }
}

int component_size(int component_type) {
    switch (component_type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
        default: return 0;
    }
}

// One component as a double; normalized integers map to [0,1] / [-1,1] as the glTF spec says.
double read_component(const unsigned char* p, int component_type, bool normalized) {
    switch (component_type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            int8_t v; std::memcpy(&v, p, 1);
            return normalized ? std::max(v / 127.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
            uint8_t v; std::memcpy(&v, p, 1);
            return normalized ? v / 255.0 : v;
        }
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t v; std::memcpy(&v, p, 2);
            return normalized ? std::max(v / 32767.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t v; std::memcpy(&v, p, 2);
            return normalized ? v / 65535.0 : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t v; std::memcpy(&v, p, 4);
            return v;
        }
        case TINYGLTF_COMPONENT_TYPE_FLOAT:
        default: {
            float v; std::memcpy(&v, p, 4);
            return v;
        }
    }
}

// The bytes of a bufferView, checked to lie within its buffer. Every sum and product in these
// checks is of numbers from the file, so each is written so that it cannot wrap around:
// `a + b > size` becomes `a > size || b > size - a`.
std::span<const uint8_t> view_bytes(const Context& ctx, int view_index, const std::string& where) {
    const auto& m = ctx.model;
    if (view_index < 0 || size_t(view_index) >= m.bufferViews.size())
        ctx.fail(where, "bufferView index out of range", "0.." + std::to_string(int(m.bufferViews.size()) - 1),
                 std::to_string(view_index));
    const tinygltf::BufferView& view = m.bufferViews[view_index];
    const std::string vpath = idx("bufferViews", view_index);
    if (view.buffer < 0 || size_t(view.buffer) >= m.buffers.size())
        ctx.fail(vpath + "/buffer", "buffer index out of range",
                 "0.." + std::to_string(int(m.buffers.size()) - 1), std::to_string(view.buffer));
    const std::vector<unsigned char>& data = m.buffers[view.buffer].data;
    if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset)
        ctx.fail(vpath, "bufferView extends past its buffer",
                 "byteOffset + byteLength <= " + std::to_string(data.size()),
                 "byteOffset " + std::to_string(view.byteOffset) + ", byteLength " + std::to_string(view.byteLength));
    return {data.data() + view.byteOffset, view.byteLength};
}

// Locates `count` elements of `elem_size` bytes in a bufferView, checking every byte range; the
// last element's end, `offset + stride * (count - 1) + elem_size`, is checked by a division.
const unsigned char* view_data(const Context& ctx, int view_index, size_t byte_offset, size_t count,
                               size_t elem_size, size_t* stride_out, const std::string& where) {
    const std::span<const uint8_t> bytes = view_bytes(ctx, view_index, where);
    const tinygltf::BufferView& view = ctx.model.bufferViews[view_index];
    const std::string vpath = idx("bufferViews", view_index);
    const size_t stride = view.byteStride ? view.byteStride : elem_size;
    if (stride < elem_size)
        ctx.fail(vpath + "/byteStride", "byteStride smaller than the element",
                 ">= " + std::to_string(elem_size), std::to_string(stride));
    if (count > 0) {
        const size_t avail = byte_offset > view.byteLength ? 0 : view.byteLength - byte_offset;
        if (byte_offset > view.byteLength || elem_size > avail || count - 1 > (avail - elem_size) / stride)
            ctx.fail(where, "accessor reads past the end of its bufferView",
                     std::to_string(count) + " elements of " + std::to_string(elem_size) + " bytes, " +
                         std::to_string(stride) + " apart, from byteOffset " + std::to_string(byte_offset) +
                         " within bufferView " + std::to_string(view_index),
                     "bufferView byteLength " + std::to_string(view.byteLength));
    } else if (byte_offset > view.byteLength) {
        ctx.fail(where + "/byteOffset", "byteOffset past the end of its bufferView",
                 "<= " + std::to_string(view.byteLength), std::to_string(byte_offset));
    }
    *stride_out = stride;
    return bytes.data() + byte_offset;
}

// An accessor without a bufferView is all zeros (plus its sparse values): a few bytes of JSON can
// ask for any count, so its decoded size is capped. Accessors on a bufferView are capped by the
// bytes behind them.
constexpr size_t kMaxZeroAccessorBytes = size_t(256) << 20;

const char* acc_type_name(int type) {
    switch (type) {
        case TINYGLTF_TYPE_SCALAR: return "SCALAR";
        case TINYGLTF_TYPE_VEC2: return "VEC2";
        case TINYGLTF_TYPE_VEC3: return "VEC3";
        case TINYGLTF_TYPE_VEC4: return "VEC4";
        case TINYGLTF_TYPE_MAT2: return "MAT2";
        case TINYGLTF_TYPE_MAT3: return "MAT3";
        default: return "MAT4";
    }
}

// Reads an accessor as doubles, `components` per element (sparse accessors applied).
std::vector<double> read_accessor(const Context& ctx, int accessor_index, int expected_components,
                                  const std::string& where) {
    const auto& m = ctx.model;
    if (accessor_index < 0 || size_t(accessor_index) >= m.accessors.size())
        ctx.fail(where, "accessor index out of range", "0.." + std::to_string(int(m.accessors.size()) - 1),
                 std::to_string(accessor_index));
    const tinygltf::Accessor& acc = m.accessors[accessor_index];
    const std::string apath = idx("accessors", accessor_index);
    const int nc = component_count(acc.type);
    const int cs = component_size(acc.componentType);
    if (nc == 0 || cs == 0) ctx.fail(apath, "unknown accessor type or componentType");
    if (expected_components && nc != expected_components)
        ctx.fail(apath + "/type", "wrong accessor type for " + where,
                 std::to_string(expected_components) + " components", std::to_string(nc));
    // Bounds first, allocation second: a forged count must not become a huge allocation.
    size_t stride = 0;
    const unsigned char* base = nullptr;
    if (acc.bufferView >= 0)
        base = view_data(ctx, acc.bufferView, acc.byteOffset, acc.count, size_t(nc) * cs, &stride, apath);
    else if (acc.count > kMaxZeroAccessorBytes / sizeof(double) / size_t(nc))
        ctx.fail(apath + "/count", "accessor without a bufferView is too large",
                 "at most " + std::to_string(kMaxZeroAccessorBytes / sizeof(double) / size_t(nc)) + " elements of type " +
                     acc_type_name(acc.type) + " (256 MiB decoded)",
                 std::to_string(acc.count));
    std::vector<double> out(acc.count * size_t(nc), 0.0);
    if (base) {
        for (size_t i = 0; i < acc.count; ++i)
            for (int c = 0; c < nc; ++c)
                out[i * nc + c] = read_component(base + i * stride + size_t(c) * cs, acc.componentType,
                                                 acc.normalized);
    }
    if (acc.sparse.isSparse) {
        const auto& sp = acc.sparse;
        size_t istride = 0, vstride = 0;
        const int ics = component_size(sp.indices.componentType);
        if (sp.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
            sp.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            sp.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            ctx.fail(apath + "/sparse/indices/componentType", "sparse indices must be unsigned integers",
                     "5121, 5123 or 5125", std::to_string(sp.indices.componentType));
        if (sp.count < 0) ctx.fail(apath + "/sparse/count", "negative count", "a count >= 0", std::to_string(sp.count));
        const unsigned char* ib = view_data(ctx, sp.indices.bufferView, sp.indices.byteOffset,
                                            sp.count, ics, &istride, apath + "/sparse/indices");
        const unsigned char* vb = view_data(ctx, sp.values.bufferView, sp.values.byteOffset, sp.count,
                                            size_t(nc) * cs, &vstride, apath + "/sparse/values");
        for (int s = 0; s < sp.count; ++s) {
            const size_t target = size_t(read_component(ib + s * istride, sp.indices.componentType, false));
            if (target >= acc.count)
                ctx.fail(apath + "/sparse/indices", "sparse index out of range",
                         "< " + std::to_string(acc.count), std::to_string(target));
            for (int c = 0; c < nc; ++c)
                out[target * nc + c] = read_component(vb + s * vstride + size_t(c) * cs, acc.componentType,
                                                      acc.normalized);
        }
    }
    for (double v : out)
        if (!std::isfinite(v)) ctx.fail(apath, "non-finite value in accessor", "finite numbers", "NaN or Inf");
    return out;
}

template <int N>
std::vector<glm::vec<N, float>> read_vectors(const Context& ctx, int accessor, const std::string& where) {
    const std::vector<double> raw = read_accessor(ctx, accessor, N, where);
    std::vector<glm::vec<N, float>> out(raw.size() / N);
    for (size_t i = 0; i < out.size(); ++i)
        for (int c = 0; c < N; ++c) out[i][c] = float(raw[i * N + c]);
    return out;
}

// ---- Node transforms --------------------------------------------------------------------------

dmat4 local_matrix(const Context& ctx, const tinygltf::Node& node, size_t node_index) {
    const std::string where = idx("nodes", node_index);
    auto check = [&](const std::vector<double>& v, size_t n, const char* key) {
        if (!v.empty() && v.size() != n)
            ctx.fail(where + "/" + key, "wrong array length", std::to_string(n) + " numbers",
                     std::to_string(v.size()));
        for (size_t i = 0; i < v.size(); ++i)
            if (!std::isfinite(v[i]))
                ctx.fail(where + "/" + key + "/" + std::to_string(i), "non-finite number in node transform",
                         "a finite number", std::to_string(v[i]));
            else if (!fits_float(v[i]))
                ctx.fail(where + "/" + key + "/" + std::to_string(i), "number in node transform beyond float range",
                         "|x| <= 3.4e38", number_text(v[i]));
    };
    check(node.matrix, 16, "matrix");
    check(node.translation, 3, "translation");
    check(node.rotation, 4, "rotation");
    check(node.scale, 3, "scale");
    if (!node.matrix.empty()) {
        dmat4 m;
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) m[c][r] = node.matrix[c * 4 + r];  // glTF is column-major
        return m;
    }
    dmat4 t(1.0), r(1.0), s(1.0);
    if (!node.translation.empty())
        t[3] = dvec4(node.translation[0], node.translation[1], node.translation[2], 1.0);
    if (!node.rotation.empty()) {
        const dquat q = quat_from_xyzw({node.rotation[0], node.rotation[1], node.rotation[2], node.rotation[3]});
        const double len = std::sqrt(glm::dot(q, q));
        if (std::abs(len - 1.0) > 1e-3)
            ctx.fail(where + "/rotation", "rotation quaternion is not unit length", "|q| = 1 (within 1e-3)",
                     "|q| = " + std::to_string(len));
        r = dmat4(glm::mat3_cast(glm::normalize(q)));
    }
    if (!node.scale.empty()) s = glm::scale(dmat4(1.0), dvec3(node.scale[0], node.scale[1], node.scale[2]));
    return t * r * s;
}

// ---- Textures and materials -------------------------------------------------------------------

WrapMode wrap_mode(int gl) {
    switch (gl) {
        case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: return WrapMode::clamp_to_edge;
        case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: return WrapMode::mirrored_repeat;
        default: return WrapMode::repeat;
    }
}

struct ImageCache {
    std::map<int, TextureImage> decoded;  // glTF image index -> decoded pixels (by decode_images)
    std::map<int, std::string> failures;
    std::map<int, uint64_t> content;  // glTF image index -> hash of its encoded bytes
    // Encoded bytes of the images in files and data URIs, kept from tinygltf's callback (which
    // frees them when it returns) until decode_images decodes them all at once.
    std::map<int, std::pair<std::vector<uint8_t>, std::string>> encoded;
    std::vector<int> in_buffer_views;                 // decoded after loading, once their ranges are checked
    std::optional<std::pair<int, std::string>> refused;  // the lowest-numbered image over the size limits
};

// tinygltf hands us the encoded bytes of each image (external file or data URI); they are copied
// (compressed, a fraction of the decoded size) and decoded after loading. tinygltf does not check
// that an image's bufferView lies within its buffer, so those bytes are not read here but after
// loading, by decode_images, once view_bytes has checked the range.
bool decode_image(tinygltf::Image* image, int image_index, std::string*, std::string*, int, int,
                  const unsigned char* bytes, int size, void* user) {
    auto* cache = static_cast<ImageCache*>(user);
    if (image->bufferView >= 0) {
        cache->in_buffer_views.push_back(image_index);
        return true;
    }
    const std::string name = image->uri.empty() ? "image " + std::to_string(image_index) : image->uri;
    cache->encoded[image_index] = {std::vector<uint8_t>(bytes, bytes + std::max(size, 0)), name};
    return true;
}

// Decodes every image, concurrently (TBB: one task per image; JPEG / PNG decoding is serial
// within an image). A failure is recorded, not fatal: the texture falls back to the material's
// factor. An image over the size limits is refused (the caller throws, naming the lowest index
// refused, whatever order the tasks ran in).
void decode_images(const Context& ctx, ImageCache& cache) {
    struct Job {
        int index;
        std::span<const uint8_t> bytes;
        std::string name;
        uint64_t hash = 0;
        TextureImage image;
        std::string failure, refusal;
    };
    std::vector<Job> jobs;
    for (auto& [i, e] : cache.encoded) jobs.push_back({i, e.first, e.second});
    for (int i : cache.in_buffer_views) {
        const int view = ctx.model.images[i].bufferView;
        jobs.push_back({i, view_bytes(ctx, view, idx("images", i) + "/bufferView"), "image " + std::to_string(i)});
    }
    tbb::parallel_for(size_t(0), jobs.size(), [&](size_t k) {
        Job& j = jobs[k];
        j.hash = ContentHash().add(j.bytes).value();
        try {
            j.image = read_texture_memory(j.bytes, j.name);
            if (j.image.rgba8) j.image.rgba8 = make_tiled_rgba8(j.image.rgba8.get(), j.image.width, j.image.height);
        } catch (const ImageTooLarge& e) {
            j.refusal = e.what();
        } catch (const std::exception& e) {
            j.failure = e.what();
        }
    });
    for (Job& j : jobs) {
        cache.content[j.index] = j.hash;
        if (!j.refusal.empty()) {
            if (!cache.refused || j.index < cache.refused->first) cache.refused.emplace(j.index, j.refusal);
        } else if (!j.failure.empty()) {
            cache.failures[j.index] = j.failure;
        } else {
            cache.decoded[j.index] = std::move(j.image);
        }
    }
    cache.encoded.clear();
}

class MaterialBuilder {
public:
    MaterialBuilder(Context& ctx, ImageCache& images, Scene& scene) : m_ctx(ctx), m_images(images), m_scene(scene) {}

    Material build(const tinygltf::Material& gm, size_t mi) {
        const std::string where = idx("materials", mi);
        Material m;
        m.name = gm.name.empty() ? "material " + std::to_string(mi) : gm.name;
        const auto& pbr = gm.pbrMetallicRoughness;
        m.base_color = vec4(vec_from(pbr.baseColorFactor, 4, where + "/pbrMetallicRoughness/baseColorFactor", vec4(1.0f)));
        m.base_color_texture = texture_ref(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord,
                                           pbr.baseColorTexture.extensions, true, where + "/pbrMetallicRoughness/baseColorTexture");
        m.metallic = std::clamp(float(pbr.metallicFactor), 0.0f, 1.0f);
        m.roughness = std::clamp(float(pbr.roughnessFactor), 0.0f, 1.0f);
        m.metallic_roughness_texture = texture_ref(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord,
                                                   pbr.metallicRoughnessTexture.extensions, false,
                                                   where + "/pbrMetallicRoughness/metallicRoughnessTexture");
        m.normal_texture = texture_ref(gm.normalTexture.index, gm.normalTexture.texCoord, gm.normalTexture.extensions,
                                       false, where + "/normalTexture");
        m.normal_scale = float(gm.normalTexture.scale);
        if (gm.occlusionTexture.index >= 0)
            m_ctx.warn_once("occlusion textures are ignored: the path tracer computes occlusion");
        m.emissive = vec3(vec_from(gm.emissiveFactor, 3, where + "/emissiveFactor", vec4(0.0f)));
        m.emissive_texture = texture_ref(gm.emissiveTexture.index, gm.emissiveTexture.texCoord,
                                         gm.emissiveTexture.extensions, true, where + "/emissiveTexture");
        if (gm.alphaMode == "MASK") m.alpha_mode = AlphaMode::mask;
        else if (gm.alphaMode == "BLEND") m.alpha_mode = AlphaMode::blend;
        else if (gm.alphaMode != "OPAQUE" && !gm.alphaMode.empty())
            m_ctx.fail(where + "/alphaMode", "unknown alphaMode", "OPAQUE, MASK or BLEND", gm.alphaMode);
        m.alpha_cutoff = float(gm.alphaCutoff);
        m.double_sided = gm.doubleSided;

        for (const auto& [name, ext] : gm.extensions) {
            const std::string ewhere = where + "/extensions/" + name;
            if (name == "KHR_materials_emissive_strength") {
                m.emissive *= number(ext, "emissiveStrength", 1.0, ewhere);
                if (!all_finite(m.emissive))
                    m_ctx.fail(ewhere + "/emissiveStrength", "emissiveFactor x emissiveStrength beyond float range",
                               "a product <= 3.4e38", number_text(ext.Get("emissiveStrength").GetNumberAsDouble()));
            } else if (name == "KHR_materials_ior") {
                m.ior = number(ext, "ior", 1.5, ewhere);
            } else if (name == "KHR_materials_specular") {
                m.specular = number(ext, "specularFactor", 1.0, ewhere);
                if (ext.Has("specularColorFactor")) m.specular_color = vec3(value_vec(ext.Get("specularColorFactor"), 3, ewhere + "/specularColorFactor"));
                m.specular_texture = value_texture(ext, "specularTexture", false, ewhere);
                m.specular_color_texture = value_texture(ext, "specularColorTexture", true, ewhere);
            } else if (name == "KHR_materials_unlit") {
                m.unlit = true;
            } else if (!read_material_extension(name, ext, ewhere, extension_context(), m)) {
                m_ctx.warn_once("material extension " + name + " is not supported; ignored");
            }
        }
        if (m.unlit) {
            // KHR_materials_unlit shows the base colour (x texture x COLOR_0) whatever the light. A
            // path tracer does that with a black surface emitting that radiance (its other
            // properties, emission included, are ignored, as the extension says); it then also
            // lights its surroundings, as any emitter does. Alpha is kept.
            m.emissive = vec3(m.base_color);
            m.emissive_texture = m.base_color_texture;
            m.base_color = vec4(vec3(0.0f), m.base_color.a);
            m.metallic = 0.0f;
            m.specular = 0.0f;
            m.normal_texture = {};
            m.layered = false;  // nor transmits, nor has a coat or sheen
        }
        return m;
    }

private:
    // The readers below, for the lobe extensions' parser (scene/gltf_material_extensions.cpp).
    MaterialContext extension_context() {
        MaterialContext c;
        c.number = [this](const tinygltf::Value& o, const char* k, double f, const std::string& w) { return number(o, k, f, w); };
        c.color = [this](const tinygltf::Value& o, const char* k, vec3 f, const std::string& w) {
            return o.Has(k) ? vec3(value_vec(o.Get(k), 3, w + "/" + k)) : f;
        };
        c.texture = [this](const tinygltf::Value& o, const char* k, bool srgb, const std::string& w) {
            return value_texture(o, k, srgb, w);
        };
        c.normal_texture = [this](const tinygltf::Value& o, const char* k, float* scale, const std::string& w) {
            if (o.Has(k)) *scale = number(o.Get(k), "scale", 1.0, w + "/" + k);
            return value_texture(o, k, false, w);
        };
        return c;
    }
    vec4 vec_from(const std::vector<double>& v, size_t n, const std::string& where, vec4 fallback) {
        if (v.empty()) return fallback;
        if (v.size() != n) m_ctx.fail(where, "wrong array length", std::to_string(n) + " numbers", std::to_string(v.size()));
        vec4 out = fallback;
        for (size_t i = 0; i < n; ++i) {
            if (!std::isfinite(v[i])) m_ctx.fail(where + "/" + std::to_string(i), "non-finite number", "a finite number", std::to_string(v[i]));
            if (!fits_float(v[i])) m_ctx.fail(where + "/" + std::to_string(i), "number beyond float range", "|x| <= 3.4e38", number_text(v[i]));
            out[int(i)] = float(v[i]);
        }
        return out;
    }
    vec4 value_vec(const tinygltf::Value& v, size_t n, const std::string& where) {
        if (!v.IsArray() || v.ArrayLen() != n) m_ctx.fail(where, "wrong value", "an array of " + std::to_string(n) + " numbers");
        std::vector<double> d;
        for (size_t i = 0; i < n; ++i) {
            if (!v.Get(int(i)).IsNumber()) m_ctx.fail(where + "/" + std::to_string(i), "wrong type", "a number");
            d.push_back(v.Get(int(i)).GetNumberAsDouble());
        }
        return vec_from(d, n, where, vec4(0.0f));
    }
    float number(const tinygltf::Value& obj, const char* key, double fallback, const std::string& where) {
        if (!obj.Has(key)) return float(fallback);
        const tinygltf::Value& v = obj.Get(key);
        if (!v.IsNumber() || !std::isfinite(v.GetNumberAsDouble()))
            m_ctx.fail(where + "/" + key, "wrong value", "a finite number");
        if (!fits_float(v.GetNumberAsDouble()))
            m_ctx.fail(where + "/" + key, "number beyond float range", "|x| <= 3.4e38", number_text(v.GetNumberAsDouble()));
        return float(v.GetNumberAsDouble());
    }
    TextureRef value_texture(const tinygltf::Value& obj, const char* key, bool srgb, const std::string& where) {
        if (!obj.Has(key)) return {};
        const tinygltf::Value& t = obj.Get(key);
        const std::string twhere = where + "/" + key;
        if (!t.Has("index") || !t.Get("index").IsNumber()) m_ctx.fail(twhere + "/index", "missing texture index", "an integer");
        const int texcoord = t.Has("texCoord") ? number_as_int(t.Get("texCoord")) : 0;
        tinygltf::ExtensionMap exts;
        if (t.Has("extensions")) {
            const tinygltf::Value& e = t.Get("extensions");
            for (const std::string& k : e.Keys()) exts[k] = e.Get(k);
        }
        const int index = number_as_int(t.Get("index"));
        if (index < 0) m_ctx.fail(twhere + "/index", "texture index out of range", "a texture index", describe_value(t.Get("index")));
        return texture_ref(index, texcoord, exts, srgb, twhere);
    }

    TextureRef texture_ref(int texture_index, int texcoord, const tinygltf::ExtensionMap& exts, bool srgb,
                           const std::string& where) {
        TextureRef ref;
        if (texture_index < 0) return ref;
        const auto& m = m_ctx.model;
        if (size_t(texture_index) >= m.textures.size())
            m_ctx.fail(where + "/index", "texture index out of range", "0.." + std::to_string(int(m.textures.size()) - 1),
                       std::to_string(texture_index));
        if (texcoord < 0 || texcoord > 1) {
            m_ctx.warn_once("TEXCOORD_" + std::to_string(texcoord) + " is not supported (only 0 and 1); texture ignored");
            return ref;
        }
        ref.texcoord = uint8_t(texcoord);
        for (const auto& [name, ext] : exts) {
            if (name != "KHR_texture_transform") {
                m_ctx.warn_once("texture extension " + name + " is not supported; ignored");
                continue;
            }
            const std::string ewhere = where + "/extensions/KHR_texture_transform";
            vec2 offset(0.0f), scale(1.0f);
            if (ext.Has("offset")) offset = vec2(value_vec(ext.Get("offset"), 2, ewhere + "/offset"));
            if (ext.Has("scale")) scale = vec2(value_vec(ext.Get("scale"), 2, ewhere + "/scale"));
            const float rotation = number(ext, "rotation", 0.0, ewhere);
            if (ext.Has("texCoord")) ref.texcoord = uint8_t(std::clamp(number_as_int(ext.Get("texCoord")), 0, 1));
            // translation * rotation * scale. The rotation turns UVs so that the texture turns
            // counter-clockwise on screen: glTF's V axis points down, so in (u, v) this is
            // [[c, s], [-s, c]] (columns (c, -s), (s, c)), the sign that Khronos's
            // TextureTransformTest marks correct (the GLSL printed in the extension's README
            // has the opposite sign and points that test's arrow at its red marker).
            const mat3 t(1, 0, 0, 0, 1, 0, offset.x, offset.y, 1);
            const float c = std::cos(rotation), s = std::sin(rotation);
            const mat3 r(c, -s, 0, s, c, 0, 0, 0, 1);
            const mat3 sc(scale.x, 0, 0, 0, scale.y, 0, 0, 0, 1);
            ref.uv_transform = t * r * sc;
        }
        ref.texture = scene_texture(texture_index, srgb, where);
        return ref;
    }

    // Decodes (once per glTF texture and colour space) into a Scene texture; -1 if unavailable.
    int32_t scene_texture(int texture_index, bool srgb, const std::string& where) {
        const auto key = std::make_pair(texture_index, srgb);
        if (auto it = m_made.find(key); it != m_made.end()) return it->second;
        const auto& m = m_ctx.model;
        const tinygltf::Texture& gt = m.textures[texture_index];
        int32_t result = -1;
        const int source = gt.source;
        if (source < 0 || size_t(source) >= m.images.size()) {
            if (!gt.extensions.empty())
                m_ctx.warn_once("texture " + std::to_string(texture_index) + " has no source this renderer can read (" +
                                gt.extensions.begin()->first + "); using a white texture");
            else
                m_ctx.fail(idx("textures", texture_index) + "/source", "image index out of range",
                           "0.." + std::to_string(int(m.images.size()) - 1), std::to_string(source));
        } else if (auto it = m_images.decoded.find(source); it == m_images.decoded.end()) {
            const tinygltf::Image& gi = m.images[source];
            const std::string name = gi.uri.empty() ? "image " + std::to_string(source) : "'" + gi.uri + "'";
            auto f = m_images.failures.find(source);
            m_ctx.warn_once("cannot load texture " + name + (f != m_images.failures.end() ? " (" + f->second + ")" : " (file missing or unreadable)") +
                            "; using the material's factor alone (" + where + ")");
        } else {
            const TextureImage& img = it->second;
            Texture tex;
            tex.width = img.width;
            tex.height = img.height;
            tex.name = m.images[source].uri.empty() ? "image " + std::to_string(source) : m.images[source].uri;
            if (img.rgba8) {  // shared with the other textures of this image; sRGB decoded at lookup
                tex.rgba8 = img.rgba8;
                tex.srgb = srgb;
            } else if (!srgb) {
                tex.rgba32f = img.rgba32f;
            } else {  // a 16-bit or float colour texture: linearised here, in its own copy
                const size_t n = size_t(img.width) * size_t(img.height) * 4;
                std::shared_ptr<float[]> lin(new float[n]);
                for (size_t i = 0; i < n; ++i) lin[i] = (i % 4 == 3) ? img.rgba32f[i] : srgb_to_linear(img.rgba32f[i]);
                tex.rgba32f = std::move(lin);
            }
            if (gt.sampler >= 0 && size_t(gt.sampler) < m.samplers.size()) {
                const tinygltf::Sampler& s = m.samplers[gt.sampler];
                tex.wrap_s = wrap_mode(s.wrapS);
                tex.wrap_t = wrap_mode(s.wrapT);
                tex.nearest = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
            }
            result = int32_t(m_scene.textures.size());
            m_scene.textures.push_back(std::move(tex));
        }
        m_made[key] = result;
        return result;
    }

    Context& m_ctx;
    ImageCache& m_images;
    Scene& m_scene;
    std::map<std::pair<int, bool>, int32_t> m_made;
};

// ---- Meshes -----------------------------------------------------------------------------------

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

Mesh build_mesh(Context& ctx, const tinygltf::Mesh& gm, size_t mesh_index, const std::vector<uint32_t>& vertex_color_material,
                uint32_t default_material, const std::vector<int8_t>& normal_uv_set_by_material) {
    Mesh mesh;
    mesh.name = gm.name.empty() ? "mesh " + std::to_string(mesh_index) : gm.name;
    bool any_uv0 = false, any_uv1 = false, any_tangent = false, need_tangents = false, any_color = false;
    int tangent_uv_set = 0;
    struct Prim { std::vector<vec3> p, n; std::vector<vec4> t, c; std::vector<vec2> uv0, uv1; std::vector<uint32_t> idx; uint32_t material; uint32_t primitive = 0; };
    std::vector<Prim> prims;
    size_t degenerate = 0;
    for (size_t pi = 0; pi < gm.primitives.size(); ++pi) {
        const tinygltf::Primitive& gp = gm.primitives[pi];
        const std::string where = idx("meshes", mesh_index) + "/primitives/" + std::to_string(pi);
        if (gp.mode != TINYGLTF_MODE_TRIANGLES && gp.mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
            gp.mode != TINYGLTF_MODE_TRIANGLE_FAN && gp.mode != -1) {
            ctx.warn_once("points and lines are not rendered (mode " + std::to_string(gp.mode) + " in " + where + ")");
            continue;
        }
        if (!gp.targets.empty()) ctx.warn_once("morph targets are not supported; the base mesh is rendered");
        for (const auto& [name, ext] : gp.extensions)
            ctx.warn_once("primitive extension " + name + " is not supported; ignored");
        auto pos_it = gp.attributes.find("POSITION");
        if (pos_it == gp.attributes.end()) {
            ctx.warn_once("a primitive without POSITION is skipped (" + where + ")");
            continue;
        }
        Prim p;
        p.primitive = uint32_t(pi);
        p.p = read_vectors<3>(ctx, pos_it->second, where + "/attributes/POSITION");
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
            else ++degenerate;
        }
        p.idx = std::move(kept);
        const size_t n_materials = ctx.model.materials.size();
        if (gp.material >= 0 && size_t(gp.material) >= n_materials)
            ctx.fail(where + "/material", "material index out of range",
                     "0.." + std::to_string(int(n_materials) - 1), std::to_string(gp.material));
        p.material = gp.material >= 0 ? uint32_t(gp.material) : default_material;
        if (!p.c.empty()) p.material = vertex_color_material[p.material];
        // glTF: without normals, flat shading. Un-index so every triangle gets its face normal.
        if (p.n.empty()) {
            Prim flat;
            flat.material = p.material;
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
        if (normal_uv_set_by_material[p.material] >= 0 && p.t.empty() && !need_tangents) {
            need_tangents = true;
            tangent_uv_set = normal_uv_set_by_material[p.material];
        }
        prims.push_back(std::move(p));
    }
    if (degenerate) ctx.warn_once(std::to_string(degenerate) + " degenerate (zero-area) triangles dropped from " + mesh.name);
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
        mesh.triangle_material.insert(mesh.triangle_material.end(), p.idx.size() / 3, p.material);
        mesh.triangle_primitive.insert(mesh.triangle_primitive.end(), p.idx.size() / 3, p.primitive);
    }
    if (need_tangents) {
        const std::vector<vec2>& uv = tangent_uv_set == 1 ? mesh.uv1 : mesh.uv0;
        if (uv.empty())
            ctx.warn_once("a normal map on a mesh without TEXCOORD_" + std::to_string(tangent_uv_set) + " is ignored (" + mesh.name + ")");
        else
            generate_mikktspace_tangents(mesh, uv);
    }
    return mesh;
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

// ---- Lights -----------------------------------------------------------------------------------

void add_light(Context& ctx, Scene& scene, const tinygltf::Node& node, size_t node_index, const dmat4& world) {
    auto ext = node.extensions.find("KHR_lights_punctual");
    if (ext == node.extensions.end() || !ext->second.Has("light")) return;
    const int li = number_as_int(ext->second.Get("light"));
    if (li < 0 || size_t(li) >= ctx.model.lights.size())
        ctx.fail(idx("nodes", node_index) + "/extensions/KHR_lights_punctual/light", "light index out of range",
                 "0.." + std::to_string(int(ctx.model.lights.size()) - 1), std::to_string(li));
    const tinygltf::Light& gl = ctx.model.lights[li];
    const std::string lwhere = "/extensions/KHR_lights_punctual/lights/" + std::to_string(li);
    for (size_t i = 0; i < gl.color.size(); ++i)
        if (!fits_float(gl.color[i]))
            ctx.fail(lwhere + "/color/" + std::to_string(i), "number beyond float range", "|x| <= 3.4e38", number_text(gl.color[i]));
    if (!fits_float(gl.intensity) || !fits_float(gl.range))
        ctx.fail(lwhere + (fits_float(gl.intensity) ? "/range" : "/intensity"), "number beyond float range", "|x| <= 3.4e38",
                 number_text(fits_float(gl.intensity) ? gl.range : gl.intensity));
    for (int k = 0; k < 3; ++k)
        if (!(std::abs(world[3][k]) <= kMaxCoordinate))
            ctx.fail(idx("nodes", node_index), "light position beyond the scene extent limit",
                     "|coordinate| <= 1e15", number_text(world[3][k]));
    PunctualLight l;
    l.name = gl.name;
    vec3 colour(1.0f);
    if (gl.color.size() == 3) colour = vec3(float(gl.color[0]), float(gl.color[1]), float(gl.color[2]));
    l.intensity = colour * float(gl.intensity);
    l.range = float(gl.range);
    l.position = vec3(world[3]);
    l.direction = vec3(glm::normalize(dmat3(world) * dvec3(0.0, 0.0, -1.0)));  // lights point down local -Z
    if (gl.type == "directional") l.type = PunctualLight::Type::directional;
    else if (gl.type == "spot") {
        l.type = PunctualLight::Type::spot;
        l.cos_inner = std::cos(float(gl.spot.innerConeAngle));
        l.cos_outer = std::cos(float(gl.spot.outerConeAngle));
        if (l.cos_inner <= l.cos_outer) l.cos_inner = std::min(1.0f, l.cos_outer + 1e-4f);
    } else if (gl.type == "point") l.type = PunctualLight::Type::point;
    else {
        ctx.warn_once("light type '" + gl.type + "' is not supported; light ignored");
        return;
    }
    if (!all_finite(l.intensity))
        ctx.fail(lwhere + "/intensity", "color x intensity beyond float range", "a product <= 3.4e38", number_text(gl.intensity));
    if (l.type != PunctualLight::Type::point && !all_finite(l.direction))
        ctx.fail(idx("nodes", node_index), "light has no direction", "a node transform that keeps -Z non-zero (no zero scale)");
    if (max_component(l.intensity) > 0.0f) scene.lights.push_back(l);
}

// Animation channels on nodes (translation / rotation / scale), so a camera can ride the node
// hierarchy. Two animations driving the same property: the first one wins, with a warning.
void read_animations(Context& ctx, Scene& scene) {
    const auto& m = ctx.model;
    bool animates_meshes = false;
    for (size_t ai = 0; ai < m.animations.size(); ++ai) {
        const tinygltf::Animation& a = m.animations[ai];
        for (size_t ci = 0; ci < a.channels.size(); ++ci) {
            const tinygltf::AnimationChannel& c = a.channels[ci];
            const std::string where = idx("animations", ai) + "/channels/" + std::to_string(ci);
            if (c.target_node < 0) continue;  // the spec allows channels without a node (extensions)
            if (size_t(c.target_node) >= scene.nodes.size())
                ctx.fail(where + "/target/node", "node index out of range", "0.." + std::to_string(int(scene.nodes.size()) - 1), std::to_string(c.target_node));
            if (c.sampler < 0 || size_t(c.sampler) >= a.samplers.size())
                ctx.fail(where + "/sampler", "sampler index out of range", "0.." + std::to_string(int(a.samplers.size()) - 1), std::to_string(c.sampler));
            AnimationChannel ch;
            int components = 3;
            if (c.target_path == "translation") ch.target = AnimationChannel::Target::translation;
            else if (c.target_path == "scale") ch.target = AnimationChannel::Target::scale;
            else if (c.target_path == "rotation") { ch.target = AnimationChannel::Target::rotation; components = 4; }
            else {
                ctx.warn_once("animation of '" + c.target_path + "' is not supported; ignored");
                continue;
            }
            const tinygltf::AnimationSampler& smp = a.samplers[c.sampler];
            const std::string swhere = idx("animations", ai) + "/samplers/" + std::to_string(c.sampler);
            if (smp.interpolation == "STEP") ch.interpolation = AnimationChannel::Interpolation::step;
            else if (smp.interpolation == "CUBICSPLINE") ch.interpolation = AnimationChannel::Interpolation::cubic_spline;
            else if (smp.interpolation == "LINEAR" || smp.interpolation.empty()) ch.interpolation = AnimationChannel::Interpolation::linear;
            else ctx.fail(swhere + "/interpolation", "unknown interpolation", "LINEAR, STEP or CUBICSPLINE", smp.interpolation);
            ch.times = read_accessor(ctx, smp.input, 1, swhere + "/input");
            for (size_t k = 1; k < ch.times.size(); ++k)
                if (!(ch.times[k] > ch.times[k - 1]))
                    ctx.fail(swhere + "/input", "key times are not strictly increasing", "t[k] > t[k-1]",
                             "t[" + std::to_string(k) + "] = " + std::to_string(ch.times[k]) + " after " + std::to_string(ch.times[k - 1]));
            const std::vector<double> raw = read_accessor(ctx, smp.output, components, swhere + "/output");
            const size_t per_key = ch.interpolation == AnimationChannel::Interpolation::cubic_spline ? 3 : 1;
            if (raw.size() != ch.times.size() * per_key * components)
                ctx.fail(swhere + "/output", "output count does not match the key times",
                         std::to_string(ch.times.size() * per_key) + " values", std::to_string(raw.size() / components));
            // Rotation keys must be unit quaternions (a zero one normalises to NaN). Keys stored
            // as normalized integers (KHR_mesh_quantization) are only that exact to 1/127.
            const bool quantized = size_t(smp.output) < m.accessors.size() &&
                                   m.accessors[smp.output].componentType != TINYGLTF_COMPONENT_TYPE_FLOAT;
            const double unit_tolerance = quantized ? 0.02 : 1e-3;
            for (size_t v = 0; v < raw.size() / components; ++v) {
                dvec4 val(0.0);
                for (int k = 0; k < components; ++k) val[k] = raw[v * components + k];
                const bool is_key_value = per_key == 1 || v % 3 == 1;  // CUBICSPLINE: in-tangent, value, out-tangent
                if (ch.target == AnimationChannel::Target::rotation && is_key_value &&
                    !(std::abs(glm::length(val) - 1.0) <= unit_tolerance))
                    ctx.fail(swhere + "/output", "rotation key " + std::to_string(v / per_key) + " is not a unit quaternion",
                             "|q| = 1 (within " + number_text(unit_tolerance) + ")", "|q| = " + number_text(glm::length(val)));
                // Rotations stay in file order (x, y, z, w) until they are turned into dquat.
                ch.values.push_back(val);
            }
            if (ch.times.empty()) continue;
            SceneNode& node = scene.nodes[c.target_node];
            bool duplicate = false;
            for (const AnimationChannel& other : node.channels) duplicate |= other.target == ch.target;
            if (duplicate) {
                ctx.warn_once("node '" + node.name + "' has its " + c.target_path + " animated by more than one animation; the first is used");
                continue;
            }
            node.channels.push_back(std::move(ch));
            animates_meshes |= m.nodes[c.target_node].mesh >= 0;
        }
    }
    if (animates_meshes)
        ctx.warn_once("animated objects are rendered at rest; only a camera (or a node followed with --path gltf:NODE) is animated");
}

// ---- Files a glTF names -----------------------------------------------------------------------

// Reads a whole regular file. The type is checked with stat before opening, the open does not
// block (a FIFO would wait for a writer forever) and fstat checks the opened file again, so a
// FIFO, a device (/dev/zero never ends) or a folder named by a file is refused, not read.
bool read_regular_file(const fs::path& path, std::vector<uint8_t>* out, std::string* why) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
        *why = std::strerror(errno);
        return false;
    }
    auto not_regular = [&](mode_t mode) {
        *why = S_ISDIR(mode) ? "a folder" : S_ISFIFO(mode) ? "a FIFO" : S_ISSOCK(mode) ? "a socket"
             : S_ISCHR(mode) || S_ISBLK(mode) ? "a device" : "not a regular file";
        return false;
    };
    if (!S_ISREG(st.st_mode)) return not_regular(st.st_mode);
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        *why = std::strerror(errno);
        return false;
    }
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        return not_regular(st.st_mode);
    }
    out->clear();
    out->reserve(size_t(st.st_size));
    uint8_t buf[1 << 16];
    for (;;) {
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            *why = std::strerror(errno);
            ::close(fd);
            return false;
        }
        if (n == 0) break;
        out->insert(out->end(), buf, buf + n);
    }
    ::close(fd);
    return true;
}

// tinygltf's file callbacks, so that a URI in a file from a stranger reads only what sits in the
// scene's folder. tinygltf looks for a URI at base_dir + "/" + uri and then at "./" + uri (the
// current folder, whichever that is): the second is never answered. Absolute URIs and URIs that
// leave the folder, after `..` and symlinks are resolved, are refused unless allowed, and only
// regular files are read. A refused URI is recorded and answered "not found"; load_gltf_memory
// throws the refusal with its place after tinygltf returns. A URI outside the folder is refused
// before anything is known about its target, so no message tells whether or how big it is.
struct UriPolicy {
    std::string prefix;  // base_dir as tinygltf joins it, ending in '/'
    fs::path folder;     // base_dir, absolute, with symlinks resolved
    bool allow_outside = false;
    struct Refusal { std::string uri, what, expected, found; };
    std::vector<Refusal> refusals;

    std::optional<fs::path> resolve(const std::string& joined) {
        if (joined.compare(0, prefix.size(), prefix) != 0) return std::nullopt;  // the current-folder fallback
        const std::string uri = joined.substr(prefix.size());
        const fs::path given(uri);
        auto refuse = [&](const std::string& what, const std::string& expected, const std::string& found) {
            refusals.push_back({uri, what, expected, found});
            return std::nullopt;
        };
        const std::string inside = "a path inside the scene's folder " + folder.string() + " (--allow-outside-uris lifts this)";
        if (given.is_absolute() && !allow_outside) return refuse("absolute URI", inside, "'" + uri + "'");
        std::error_code ec;
        fs::path target = fs::weakly_canonical(given.is_absolute() ? given : folder / given, ec);
        if (ec) target = (given.is_absolute() ? given : folder / given).lexically_normal();
        if (!allow_outside) {
            const auto [f, t] = std::mismatch(folder.begin(), folder.end(), target.begin(), target.end());
            if (f != folder.end() || t == target.end()) return refuse("URI leaves the scene's folder", inside, "'" + uri + "'");
        }
        struct stat st {};
        if (::stat(target.c_str(), &st) != 0) return std::nullopt;  // missing: tinygltf says so
        if (!S_ISREG(st.st_mode)) {
            std::string kind;
            std::vector<uint8_t> none;
            read_regular_file(target, &none, &kind);
            return refuse("URI names " + kind + ", not a file", "a regular file", "'" + uri + "'");
        }
        return target;
    }

    static bool file_exists(const std::string& path, void* self) {
        return static_cast<UriPolicy*>(self)->resolve(path).has_value();
    }
    static std::string expand_path(const std::string& path, void*) { return path; }
    static bool read_file(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* self) {
        const std::optional<fs::path> target = static_cast<UriPolicy*>(self)->resolve(path);
        std::string why = "refused";
        if (target && read_regular_file(*target, out, &why)) return true;
        if (err) *err += why;
        return false;
    }
    static bool write_file(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
        if (err) *err += "orbitrace does not write glTF files";
        return false;
    }
};

// A URI decoded as tinygltf decodes it before looking for the file: %XX escapes, '+' a space.
std::string percent_decoded(const std::string& uri) {
    std::string out;
    for (size_t i = 0; i < uri.size(); ++i) {
        if (uri[i] == '+') {
            out += ' ';
        } else if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit((unsigned char)uri[i + 1]) &&
                   std::isxdigit((unsigned char)uri[i + 2])) {
            out += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
            i += 2;
        } else {
            out += uri[i];
        }
    }
    return out;
}

// Where a refused URI sits (e.g. "/buffers/0/uri"), looked up in the JSON on this error path only.
std::string uri_place(std::string_view json_text, const std::string& uri) {
    const nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, /*allow_exceptions=*/false);
    if (!doc.is_object()) return {};
    for (const char* list : {"buffers", "images"}) {
        const auto it = doc.find(list);
        if (it == doc.end() || !it->is_array()) continue;
        for (size_t i = 0; i < it->size(); ++i) {
            const nlohmann::json& item = (*it)[i];
            if (!item.is_object() || !item.contains("uri") || !item["uri"].is_string()) continue;
            const std::string u = item["uri"].get<std::string>();
            if (u == uri || percent_decoded(u) == uri) return idx(list, i) + "/uri";
        }
    }
    return {};
}

}  // namespace

bool gltf_extension_supported(const std::string& name) { return kSupportedExtensions.count(name) > 0; }

namespace {

void check_required_extensions(const std::string& fname, const tinygltf::Model& model) {
    for (const std::string& e : model.extensionsRequired)
        if (!kSupportedExtensions.count(e)) {
            std::string supported;
            for (const std::string& name : kSupportedExtensions) supported += (supported.empty() ? "" : ", ") + name;
            throw input_error(fname + ":/extensionsRequired", "requires extension " + e + ", which orbitrace does not support",
                              "only extensions orbitrace supports (" + supported + ")", e);
        }
}

}  // namespace

Scene load_gltf(const fs::path& file, const LoadOptions& options) {
    const std::string fname = file.string();
    std::error_code ec;
    if (!fs::exists(file, ec)) throw input_error(fname, "scene file not found");
    if (fs::is_directory(file, ec)) throw input_error(fname, "is a folder", "a .gltf or .glb file");
    std::vector<uint8_t> bytes;
    std::string why;
    if (!read_regular_file(file, &bytes, &why)) throw input_error(fname, "cannot read scene file", "a regular, readable file", why);
    std::string ext = file.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".glb" && bytes.size() < 12)
        throw input_error(fname, "truncated GLB file", "a 12-byte header", std::to_string(bytes.size()) + " bytes");
    if (ext == ".glb" && std::memcmp(bytes.data(), "glTF", 4) != 0)
        throw input_error(fname, "not a GLB file", "the magic 'glTF'", "other bytes");
    Scene scene = load_gltf_memory(bytes, file.parent_path(), fname, options);
    scene.file = file;
    return scene;
}

Scene load_gltf_memory(std::span<const uint8_t> bytes, const fs::path& base_dir, const std::string& fname,
                       const LoadOptions& options) {
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    ImageCache images;
    loader.SetImageLoader(decode_image, &images);
    const std::string base = base_dir.empty() ? std::string(".") : base_dir.string();
    UriPolicy uris;
    uris.prefix = base.back() == '/' ? base : base + "/";
    std::error_code ec;
    const fs::path folder = fs::absolute(base, ec);
    uris.folder = fs::weakly_canonical(folder, ec);
    if (ec) uris.folder = folder.lexically_normal();
    uris.allow_outside = options.allow_outside_uris;
    loader.SetFsCallbacks({&UriPolicy::file_exists, &UriPolicy::expand_path, &UriPolicy::read_file,
                           &UriPolicy::write_file, &uris});
    std::string err, warn;
    bool ok = false;
    // The GLB magic decides, not the name.
    const bool is_glb = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    if (bytes.size() > 0xFFFFFFFFu) throw input_error(fname, "file too large", "at most 4 GiB");
    // The JSON (a GLB's first chunk) is checked for depth before tinygltf parses it: its parser,
    // its extras and our messages all recurse once per level.
    std::string_view json_text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    size_t json_at = 0;
    if (is_glb) {
        uint32_t chunk_length = 0;
        if (bytes.size() >= 20) std::memcpy(&chunk_length, bytes.data() + 12, 4);
        json_at = 20;
        json_text = bytes.size() >= 20 ? json_text.substr(20, std::min<size_t>(chunk_length, bytes.size() - 20)) : std::string_view();
    }
    json_input::check_json_depth(json_text, fname, json_at);
    if (is_glb) ok = loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), unsigned(bytes.size()), base);
    else ok = loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()), unsigned(bytes.size()), base);
    if (!uris.refusals.empty()) {
        const UriPolicy::Refusal& r = uris.refusals.front();
        const std::string place = uri_place(json_text, r.uri);
        throw input_error(place.empty() ? fname : fname + ":" + place, r.what, r.expected, r.found);
    }

    Context ctx{model, fname, options.warn ? options.warn : [](const std::string& m) {
        std::fprintf(stderr, "orbitrace: warning: %s\n", m.c_str());
    }, {}};
    // tinygltf reports a missing buffer as "File not found : <uri>": name its place and folder.
    const std::string not_found = "File not found : ";
    if (const size_t at = err.find(not_found); !ok && at != std::string::npos) {
        const size_t end = err.find('\n', at);
        const std::string uri = err.substr(at + not_found.size(), end == std::string::npos ? end : end - at - not_found.size());
        const std::string place = uri_place(json_text, uri);
        throw input_error(place.empty() ? fname : fname + ":" + place, "buffer file not found",
                          "'" + uri + "' in the scene's folder " + uris.folder.string());
    }
    if (!ok || !err.empty()) {
        // tinygltf stops at the first accessor a compression extension (Draco, meshopt) left
        // without a bufferView: name the extension the file requires instead of that symptom.
        const nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, false);
        if (doc.is_object() && doc.contains("extensionsRequired") && doc["extensionsRequired"].is_array())
            for (const auto& e : doc["extensionsRequired"])
                if (e.is_string() && !kSupportedExtensions.count(e.get<std::string>()))
                    model.extensionsRequired.push_back(e.get<std::string>());
        check_required_extensions(fname, model);
        std::string msg = err.empty() ? "cannot parse glTF" : err;
        while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
        throw input_error(fname, msg);
    }
    decode_images(ctx, images);
    if (images.refused)
        throw input_error(fname + ":" + idx("images", images.refused->first), images.refused->second);
    // tinygltf reports images it could not find as warnings; they are repeated by our own texture
    // warnings with context, so only the rest is passed on.
    size_t start = 0;
    while (start < warn.size()) {
        size_t end = warn.find('\n', start);
        if (end == std::string::npos) end = warn.size();
        const std::string line = warn.substr(start, end - start);
        const bool image_noise = line.rfind("File not found", 0) == 0 || line.rfind("Failed to load external 'uri' for image", 0) == 0;
        if (!line.empty() && !image_noise) ctx.warn_once(line);
        start = end + 1;
    }

    check_required_extensions(fname, model);
    for (const std::string& e : model.extensionsUsed)
        if (!kSupportedExtensions.count(e)) ctx.warn_once("extension " + e + " is not supported; it is ignored");

    Scene scene;
    scene.file = fname;
    scene.extensions_used = model.extensionsUsed;
    scene.extensions_required = model.extensionsRequired;
    // What the pixels depend on: the glTF / GLB bytes, every buffer (external .bin files and data
    // URIs resolved) and the encoded bytes of every image, in index order.
    ContentHash content;
    content.add(bytes);
    for (const tinygltf::Buffer& b : model.buffers) content.add(std::span(b.data.data(), b.data.size()));
    for (const auto& [index, h] : images.content) content.add(uint64_t(index)).add(h);
    scene.content_hash = content.value();

    // Materials (plus a default one, glTF's default material, for primitives without).
    MaterialBuilder mb(ctx, images, scene);
    for (size_t i = 0; i < model.materials.size(); ++i) scene.materials.push_back(mb.build(model.materials[i], i));
    const uint32_t default_material = uint32_t(scene.materials.size());
    Material dflt;
    dflt.name = "default";
    scene.materials.push_back(dflt);
    // Primitives with COLOR_0 use a copy of their material that reads it (Material::vertex_color),
    // so materials without vertex colours keep the shading path that never does.
    std::vector<uint32_t> vertex_color_material(scene.materials.size());
    for (size_t i = 0; i < vertex_color_material.size(); ++i) vertex_color_material[i] = uint32_t(i);
    for (const tinygltf::Mesh& gm : model.meshes)
        for (const tinygltf::Primitive& gp : gm.primitives) {
            if (!gp.attributes.count("COLOR_0")) continue;
            const uint32_t mi = gp.material >= 0 && size_t(gp.material) < model.materials.size() ? uint32_t(gp.material) : default_material;
            if (vertex_color_material[mi] != mi) continue;
            Material colored = scene.materials[mi];
            colored.vertex_color = true;
            vertex_color_material[mi] = uint32_t(scene.materials.size());
            scene.materials.push_back(std::move(colored));
        }
    std::vector<int8_t> normal_uv_set(scene.materials.size(), -1);  // TEXCOORD_n of the normal texture, -1 = none
    for (size_t i = 0; i < scene.materials.size(); ++i)
        if (scene.materials[i].normal_texture.valid()) normal_uv_set[i] = int8_t(scene.materials[i].normal_texture.texcoord);

    // Nodes of the default scene, depth first.
    std::vector<int> roots;
    int scene_index = -1;
    if (!model.scenes.empty()) {
        scene_index = model.defaultScene >= 0 ? model.defaultScene : 0;
        if (size_t(scene_index) >= model.scenes.size())
            ctx.fail("/scene", "default scene index out of range", "0.." + std::to_string(int(model.scenes.size()) - 1), std::to_string(scene_index));
        roots = model.scenes[scene_index].nodes;
    } else {
        std::vector<bool> is_child(model.nodes.size());
        for (const auto& n : model.nodes)
            for (int c : n.children) if (c >= 0 && size_t(c) < is_child.size()) is_child[c] = true;
        for (size_t i = 0; i < model.nodes.size(); ++i) if (!is_child[i]) roots.push_back(int(i));
    }
    // glTF nodes form a forest: no node is the child of two nodes. A file that breaks this can
    // double its work per level (20 levels of two children lists each: a million placements),
    // so it is refused before anything is placed. A claim is where a node is listed: the parent
    // node (-1 for the scene's roots) and the position in its list.
    struct Claim { int parent = -2; size_t slot = 0; };
    std::vector<Claim> claimed(model.nodes.size());
    auto claim_place = [&](const Claim& c) {
        return c.parent >= 0 ? idx("nodes", c.parent) + "/children/" + std::to_string(c.slot)
                             : idx("scenes", scene_index < 0 ? 0 : scene_index) + "/nodes/" + std::to_string(c.slot);
    };
    auto claim = [&](int node, const Claim& by) {
        if (claimed[node].parent != -2)
            ctx.fail(idx("nodes", node), claim_place(claimed[node]) + " and " + claim_place(by) + " both claim node " + std::to_string(node),
                     "each node in at most one children list (glTF nodes form a forest)");
        claimed[node] = by;
    };
    for (size_t p = 0; p < model.nodes.size(); ++p)
        for (size_t c = 0; c < model.nodes[p].children.size(); ++c) {
            const int child = model.nodes[p].children[c];
            if (child < 0 || size_t(child) >= model.nodes.size())
                ctx.fail(idx("nodes", p) + "/children/" + std::to_string(c), "node index out of range",
                         "0.." + std::to_string(int(model.nodes.size()) - 1), std::to_string(child));
            claim(child, {int(p), c});
        }
    // Every node's rest transform; parents are set for nodes of the default scene below.
    scene.nodes.resize(model.nodes.size());
    for (size_t i = 0; i < model.nodes.size(); ++i) {
        const tinygltf::Node& n = model.nodes[i];
        SceneNode& sn = scene.nodes[i];
        sn.name = n.name;
        const dmat4 local = local_matrix(ctx, n, i);
        sn.has_matrix = !n.matrix.empty();
        sn.matrix = local;
        if (n.translation.size() == 3) sn.translation = dvec3(n.translation[0], n.translation[1], n.translation[2]);
        if (n.rotation.size() == 4) sn.rotation = glm::normalize(quat_from_xyzw({n.rotation[0], n.rotation[1], n.rotation[2], n.rotation[3]}));
        if (n.scale.size() == 3) sn.scale = dvec3(n.scale[0], n.scale[1], n.scale[2]);
    }
    struct Placement { int node; int mesh; dmat4 world; };
    std::vector<Placement> placements;
    std::vector<int> mesh_uses(model.meshes.size(), 0);
    // An explicit stack, not recursion: a chain of 15,000 nodes must not overflow the call
    // stack. Pre-order, children in file order, as a recursive visit would place them. A node
    // is popped once to be visited and once more (`leave`) after its subtree.
    struct Visit { int node; Claim from; bool leave; };
    std::vector<Visit> stack;
    std::vector<dmat4> worlds(model.nodes.size());
    std::vector<bool> on_path(model.nodes.size(), false), visited(model.nodes.size(), false);
    std::vector<Claim> reached(model.nodes.size());
    auto visit = [&](int ni, const Claim& from) {
        const tinygltf::Node& node = model.nodes[ni];
        const dmat4 world = (from.parent >= 0 ? worlds[from.parent] : dmat4(1.0)) * scene.nodes[ni].matrix;
        worlds[ni] = world;
        for (int c : node.children) scene.nodes[c].parent = ni;
        if (node.mesh >= 0) {
            if (size_t(node.mesh) >= model.meshes.size())
                ctx.fail(idx("nodes", ni) + "/mesh", "mesh index out of range", "0.." + std::to_string(int(model.meshes.size()) - 1), std::to_string(node.mesh));
            placements.push_back({ni, node.mesh, world});
            ++mesh_uses[node.mesh];
        }
        if (node.skin >= 0) ctx.warn_once("skins are not supported; meshes are rendered in their bind pose");
        if (node.camera >= 0) {
            if (size_t(node.camera) >= model.cameras.size())
                ctx.fail(idx("nodes", ni) + "/camera", "camera index out of range", "0.." + std::to_string(int(model.cameras.size()) - 1), std::to_string(node.camera));
            const tinygltf::Camera& gc = model.cameras[node.camera];
            if (gc.type == "perspective") {
                SceneCamera cam;
                cam.name = !gc.name.empty() ? gc.name : !node.name.empty() ? node.name : "camera " + std::to_string(node.camera);
                try {
                    cam.pose = pose_from_matrix(world);
                } catch (const InputError& e) {
                    ctx.fail(idx("nodes", ni), e.what());
                }
                for (int k = 0; k < 3; ++k)
                    if (!(std::abs(cam.pose.position[k]) <= kMaxCoordinate))
                        ctx.fail(idx("nodes", ni), "camera position beyond the scene extent limit", "|coordinate| <= 1e15",
                                 number_text(cam.pose.position[k]));
                cam.node = ni;
                scene.nodes[ni].camera = int32_t(scene.cameras.size());
                if (!(gc.perspective.yfov > 0.0 && gc.perspective.yfov < kPiD))
                    ctx.fail(idx("cameras", node.camera) + "/perspective/yfov", "field of view out of range", "0 < yfov < pi", std::to_string(gc.perspective.yfov));
                cam.yfov_rad = gc.perspective.yfov;
                // The image's missing side is derived from the aspect ratio: 1e-12 would ask for
                // a frame 1.6e13 pixels high. No camera is more than 1000:1.
                if (gc.perspective.aspectRatio != 0.0 && !(gc.perspective.aspectRatio >= 1e-3 && gc.perspective.aspectRatio <= 1e3))
                    ctx.fail(idx("cameras", node.camera) + "/perspective/aspectRatio", "aspect ratio out of range",
                             "0.001 <= aspectRatio <= 1000", number_text(gc.perspective.aspectRatio));
                if (gc.perspective.aspectRatio > 0.0) cam.aspect = gc.perspective.aspectRatio;
                scene.cameras.push_back(cam);
            } else {
                ctx.warn_once("camera type '" + gc.type + "' is not supported (only perspective); camera " +
                              std::to_string(node.camera) + " ignored");
            }
        }
        add_light(ctx, scene, node, ni, world);
    };
    for (size_t r = 0; r < roots.size(); ++r) {
        stack.push_back({roots[r], {-1, r}, false});
        while (!stack.empty()) {
            const Visit v = stack.back();
            stack.pop_back();
            if (v.leave) {
                on_path[v.node] = false;
                continue;
            }
            const int ni = v.node;
            if (ni < 0 || size_t(ni) >= model.nodes.size())
                ctx.fail(claim_place(v.from), "node index out of range", "0.." + std::to_string(int(model.nodes.size()) - 1), std::to_string(ni));
            if (on_path[ni]) ctx.fail(idx("nodes", ni), "the node hierarchy has a cycle");
            // Children were claimed once each above; a node reached twice is a root of the scene
            // that is also listed as a root again or as some node's child.
            if (visited[ni])
                ctx.fail(idx("nodes", ni), claim_place(reached[ni]) + " and " + claim_place(v.from) + " both claim node " + std::to_string(ni),
                         "each node once in the scene's roots and children lists (glTF nodes form a forest)");
            reached[ni] = v.from;
            visited[ni] = on_path[ni] = true;
            visit(ni, v.from);
            stack.push_back({ni, {}, true});
            const std::vector<int>& children = model.nodes[ni].children;
            for (size_t c = children.size(); c > 0; --c) stack.push_back({children[c - 1], {ni, c - 1}, false});
        }
    }

    // Geometry is identified by its accessors, not its mesh index: files such as
    // MetalRoughSpheresNoTextures give every node its own mesh (for its own material) over the
    // same accessors. Geometry placed once is baked into world space (a one-level BVH is
    // faster); geometry placed several times is stored once and instanced, with a per-placement
    // material table when the materials differ.
    auto geometry_key = [&](int mesh_index) {
        std::vector<int> key;
        for (const tinygltf::Primitive& p : model.meshes[mesh_index].primitives) {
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
    std::map<std::vector<int>, int> geometry_uses;
    std::vector<std::vector<int>> keys(model.meshes.size());
    for (size_t i = 0; i < model.meshes.size(); ++i) keys[i] = geometry_key(int(i));
    for (const Placement& pl : placements) ++geometry_uses[keys[pl.mesh]];
    std::map<std::vector<int>, int> shared_mesh_index;
    std::vector<std::optional<std::pair<dvec3, dvec3>>> shared_bounds;  // by scene mesh index
    auto primitive_materials = [&](int mesh_index) {
        std::vector<uint32_t> out;
        for (const tinygltf::Primitive& p : model.meshes[mesh_index].primitives) {
            const uint32_t mi = p.material >= 0 && size_t(p.material) < model.materials.size() ? uint32_t(p.material) : default_material;
            out.push_back(p.attributes.count("COLOR_0") ? vertex_color_material[mi] : mi);
        }
        return out;
    };
    for (const Placement& pl : placements) {
        Instance inst;
        inst.node_name = model.nodes[pl.node].name;
        check_world_transform(ctx, pl.world, pl.node);
        const mat4 world(pl.world);
        const std::vector<int>& key = keys[pl.mesh];
        if (geometry_uses[key] == 1) {
            Mesh mesh = build_mesh(ctx, model.meshes[pl.mesh], pl.mesh, vertex_color_material, default_material, normal_uv_set);
            check_extent(ctx, object_bounds(mesh), pl.world, pl.node);
            bake_transform(mesh, world);
            inst.mesh = uint32_t(scene.meshes.size());
            scene.meshes.push_back(std::move(mesh));
        } else {
            auto it = shared_mesh_index.find(key);
            if (it == shared_mesh_index.end()) {
                it = shared_mesh_index.emplace(key, int(scene.meshes.size())).first;
                scene.meshes.push_back(build_mesh(ctx, model.meshes[pl.mesh], pl.mesh, vertex_color_material, default_material, normal_uv_set));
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
    for (const Instance& inst : scene.instances)
        for (const vec3& p : scene.meshes[inst.mesh].positions)
            scene.bounds.extend(inst.identity ? p : vec3(inst.world_from_object * vec4(p, 1.0f)));
    read_animations(ctx, scene);
    return scene;
}

}  // namespace orbitrace
