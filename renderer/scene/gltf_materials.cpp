// glTF materials (metallic-roughness and the material extensions orbitrace reads) and the
// textures they use: images decoded by OpenImageIO through tinygltf's image callback, texels made
// linear where the glTF says sRGB, samplers and KHR_texture_transform.
#include "scene/gltf_internal.h"

#include "core/hash.h"
#include "imageio/image.h"
#include "imageio/oiio_plugin.h"
#include "imageio/texture_image.h"
#include "scene/gltf_material_extensions.h"
#include "scene/spec_gloss.h"
#include "scene/texture.h"
#include "scene/texture_cache.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <exception>

namespace orbitrace::gltf_detail {

namespace {

WrapMode wrap_mode(int gl) {
    switch (gl) {
        case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: return WrapMode::clamp_to_edge;
        case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: return WrapMode::mirrored_repeat;
        default: return WrapMode::repeat;
    }
}

}  // namespace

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
        std::string failure, refusal, cache_warning;
        std::exception_ptr plugin_missing;
    };
    std::vector<Job> jobs;
    for (auto& [i, e] : cache.encoded) jobs.push_back({i, e.first, e.second});
    for (int i : cache.in_buffer_views) {
        const int view = ctx.model.images[i].bufferView;
        jobs.push_back({i, view_bytes(ctx, view, idx("images", i) + "/bufferView"), "image " + std::to_string(i)});
    }
    // With a texture cache, an image decoded by an earlier process is mapped instead (a miss,
    // including a corrupt entry, decodes and stores it again; a failure to store only warns).
    const std::filesystem::path& cache_dir = cache.texture_cache_dir;
    tbb::parallel_for(size_t(0), jobs.size(), [&](size_t k) {
        Job& j = jobs[k];
        j.hash = ContentHash().add(j.bytes).value();
        const TextureCacheKey key{j.hash, j.bytes.size()};
        try {
            if (!cache_dir.empty())
                if (std::optional<TextureImage> cached = texture_cache_load(cache_dir, key)) {
                    j.image = std::move(*cached);
                    return;
                }
            j.image = read_texture_memory(j.bytes, j.name);  // 8-bit images already in blocks
            if (!cache_dir.empty() && !texture_cache_store(cache_dir, key, j.image, &j.cache_warning))
                j.cache_warning = "texture cache not written (" + j.cache_warning + ")";
        } catch (const OiioPluginError&) {
            j.plugin_missing = std::current_exception();  // not the image's fault: the load fails
        } catch (const ImageTooLarge& e) {
            j.refusal = e.what();
        } catch (const std::exception& e) {
            j.failure = e.what();
        }
    });
    for (const Job& j : jobs)
        if (j.plugin_missing) std::rethrow_exception(j.plugin_missing);
    std::string cache_warning;  // the first only: a read-only cache folder fails for every image
    for (Job& j : jobs) {
        if (cache_warning.empty()) cache_warning = j.cache_warning;
        cache.content[j.index] = j.hash;
        cache.content_bytes[j.index] = j.bytes.size();
        if (!j.refusal.empty()) {
            if (!cache.refused || j.index < cache.refused->first) cache.refused.emplace(j.index, j.refusal);
        } else if (!j.failure.empty()) {
            cache.failures[j.index] = j.failure;
        } else {
            cache.decoded[j.index] = std::move(j.image);
        }
    }
    if (!cache_warning.empty()) ctx.warn(ctx.file + ": " + cache_warning);
    cache.cache_store_warned = !cache_warning.empty();
    cache.encoded.clear();
}

namespace {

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
            } else if (name == "KHR_materials_pbrSpecularGlossiness") {
                spec_gloss_to_metal_rough(ext, ewhere, m);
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
            m.iridescence = 0.0f;  // nor a film (the extension excludes unlit)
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
        c.fail = [this](const std::string& w, const std::string& what, const std::string& expected, double found) {
            m_ctx.fail(w, what, expected, number_text(found));
        };
        return c;
    }

    // KHR_materials_pbrSpecularGlossiness (scene/spec_gloss.h): without textures the factors are
    // converted here; with a diffuseTexture or a specularGlossinessTexture the factors are kept
    // and the shading code converts factors x texels at each point (Material::spec_gloss).
    void spec_gloss_to_metal_rough(const tinygltf::Value& ext, const std::string& where, Material& m) {
        const vec4 diffuse = ext.Has("diffuseFactor") ? value_vec(ext.Get("diffuseFactor"), 4, where + "/diffuseFactor") : vec4(1.0f);
        const vec3 specular = ext.Has("specularFactor") ? vec3(value_vec(ext.Get("specularFactor"), 3, where + "/specularFactor")) : vec3(1.0f);
        const float glossiness = number(ext, "glossinessFactor", 1.0, where);
        const MetalRoughness mr = orbitrace::spec_gloss_to_metal_rough(vec3(diffuse), specular, glossiness);
        m.base_color = vec4(mr.base_color, diffuse.a);
        m.metallic = mr.metallic;
        m.roughness = mr.roughness;
        m.metallic_roughness_texture = {};
        m.base_color_texture = value_texture(ext, "diffuseTexture", true, where);
        // RGB specular (sRGB), A glossiness (linear).
        m.spec_gloss_texture = value_texture(ext, "specularGlossinessTexture", true, where);
        if (m.base_color_texture.valid() || m.spec_gloss_texture.valid()) {
            m.spec_gloss = true;
            m.base_color = diffuse;  // the diffuse colour, times the texture and COLOR_0 where shaded
            m.spec_gloss_specular = specular;
            m.spec_gloss_glossiness = glossiness;
        }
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
        int source = gt.source;
        // EXT_texture_webp: the extension's image (WebP, which OpenImageIO decodes) replaces
        // `source`, which is then an optional fallback for viewers without WebP.
        if (auto webp = gt.extensions.find("EXT_texture_webp"); webp != gt.extensions.end() && webp->second.Has("source")) {
            source = number_as_int(webp->second.Get("source"));
            if (source < 0 || size_t(source) >= m.images.size())
                m_ctx.fail(idx("textures", texture_index) + "/extensions/EXT_texture_webp/source", "image index out of range",
                           "0.." + std::to_string(int(m.images.size()) - 1), describe_value(webp->second.Get("source")));
        }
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

}  // namespace

void select_material_variant(Context& ctx, tinygltf::Model& model, const std::string& variant, Scene& scene) {
    const std::string ext = "KHR_materials_variants";
    const std::string where = "/extensions/" + ext + "/variants";
    if (auto it = model.extensions.find(ext); it != model.extensions.end() && it->second.Has("variants")) {
        const tinygltf::Value& list = it->second.Get("variants");
        if (!list.IsArray()) ctx.fail(where, "wrong value", "an array of {\"name\": ...} objects");
        for (size_t i = 0; i < list.ArrayLen(); ++i) {
            const tinygltf::Value& v = list.Get(int(i));
            if (!v.Has("name") || !v.Get("name").IsString())
                ctx.fail(where + "/" + std::to_string(i) + "/name", "missing variant name", "a string");
            scene.material_variants.push_back(v.Get("name").Get<std::string>());
        }
    }
    if (variant.empty()) return;
    const auto chosen = std::find(scene.material_variants.begin(), scene.material_variants.end(), variant);
    if (chosen == scene.material_variants.end()) {
        std::string names;
        for (const std::string& n : scene.material_variants) names += (names.empty() ? "'" : ", '") + n + "'";
        ctx.fail(scene.material_variants.empty() ? "/extensions" : where, "no material variant named '" + variant + "'",
                 scene.material_variants.empty() ? "a file with KHR_materials_variants" : "one of " + names, variant);
    }
    const int index = int(chosen - scene.material_variants.begin());
    for (size_t mi = 0; mi < model.meshes.size(); ++mi)
        for (size_t pi = 0; pi < model.meshes[mi].primitives.size(); ++pi) {
            tinygltf::Primitive& prim = model.meshes[mi].primitives[pi];
            auto it = prim.extensions.find(ext);
            if (it == prim.extensions.end() || !it->second.Has("mappings")) continue;
            const std::string mwhere = idx("meshes", mi) + "/primitives/" + std::to_string(pi) + "/extensions/" + ext + "/mappings";
            const tinygltf::Value& mappings = it->second.Get("mappings");
            for (size_t k = 0; mappings.IsArray() && k < mappings.ArrayLen(); ++k) {
                const tinygltf::Value& m = mappings.Get(int(k));
                if (!m.Has("variants") || !m.Get("variants").IsArray()) continue;
                const tinygltf::Value& vs = m.Get("variants");
                bool hit = false;
                for (size_t j = 0; j < vs.ArrayLen(); ++j) hit |= number_as_int(vs.Get(int(j))) == index;
                if (!hit) continue;
                const int material = m.Has("material") ? number_as_int(m.Get("material")) : -1;
                if (material < 0 || size_t(material) >= model.materials.size())
                    ctx.fail(mwhere + "/" + std::to_string(k) + "/material", "material index out of range",
                             "0.." + std::to_string(int(model.materials.size()) - 1),
                             m.Has("material") ? describe_value(m.Get("material")) : std::string("none"));
                prim.material = material;
            }
        }
}

// The material stage: the file's materials in index order, then glTF's default material, then
// for each material used by a primitive with COLOR_0 a copy that reads it.
// The MIP chains of the 8-bit textures (scene/texture.h; the bounce rays' filtered lookups),
// one per image and colour interpretation (sRGB colour and data average differently), made
// concurrently (TBB: one task per chain). With a texture cache, a chain made by an earlier process
// is mapped instead (scene/texture_cache.h), and a new one stored.
namespace {
void add_mip_chains(Context& ctx, std::vector<Texture>& textures, const ImageCache& images) {
    std::map<std::pair<const void*, bool>, std::vector<size_t>> users;
    for (size_t i = 0; i < textures.size(); ++i)
        if (textures[i].rgba8) users[{textures[i].storage(), textures[i].srgb}].push_back(i);
    struct Group {
        const std::vector<size_t>* textures;
        std::optional<TextureCacheKey> key;  // the image's, when it came through decode_images
        std::string cache_warning;
    };
    std::map<const void*, TextureCacheKey> keys;  // decoded texels -> their image's key
    for (const auto& [index, image] : images.decoded)
        if (image.rgba8 && images.content.count(index) && images.content_bytes.count(index))
            keys[image.rgba8.get()] = {images.content.at(index), images.content_bytes.at(index)};
    std::vector<Group> groups;
    for (auto& [user, list] : users) {
        const auto k = keys.find(user.first);
        groups.push_back({&list, k == keys.end() ? std::nullopt : std::optional(k->second), {}});
    }
    const std::filesystem::path& dir = images.texture_cache_dir;
    tbb::parallel_for(size_t(0), groups.size(), [&](size_t k) {
        Group& g = groups[k];
        const Texture& t = textures[g.textures->front()];
        std::shared_ptr<const MipChain> chain;
        const bool cached = !dir.empty() && g.key;
        if (cached) chain = mip_cache_load(dir, *g.key, t.srgb, t.width, t.height);
        if (!chain) {
            chain = make_mip_chain(t);
            if (cached && chain && !mip_cache_store(dir, *g.key, t.srgb, t.width, t.height, *chain, &g.cache_warning))
                g.cache_warning = "MIP cache not written (" + g.cache_warning + ")";
        }
        for (size_t i : *g.textures) textures[i].mips = chain;
    });
    // One warning: a read-only folder fails for every chain (and none when the images' entries
    // already failed to store there).
    for (const Group& g : groups)
        if (!g.cache_warning.empty() && !images.cache_store_warned) {
            ctx.warn(ctx.file + ": " + g.cache_warning);
            break;
        }
}
}  // namespace

MaterialTables read_materials(Context& ctx, ImageCache& images, Scene& scene) {
    // Materials (plus a default one, glTF's default material, for primitives without).
    MaterialBuilder mb(ctx, images, scene);
    for (size_t i = 0; i < ctx.model.materials.size(); ++i) scene.materials.push_back(mb.build(ctx.model.materials[i], i));
    add_mip_chains(ctx, scene.textures, images);
    MaterialTables t;
    t.default_material = uint32_t(scene.materials.size());
    Material dflt;
    dflt.name = "default";
    scene.materials.push_back(dflt);
    // Primitives with COLOR_0 use a copy of their material that reads it (Material::vertex_color),
    // so materials without vertex colours keep the shading path that never does.
    std::vector<uint32_t>& vertex_color_material = t.vertex_color_material;
    vertex_color_material.resize(scene.materials.size());
    for (size_t i = 0; i < vertex_color_material.size(); ++i) vertex_color_material[i] = uint32_t(i);
    for (const tinygltf::Mesh& gm : ctx.model.meshes)
        for (const tinygltf::Primitive& gp : gm.primitives) {
            if (!gp.attributes.count("COLOR_0")) continue;
            const uint32_t mi = gp.material >= 0 && size_t(gp.material) < ctx.model.materials.size() ? uint32_t(gp.material) : t.default_material;
            if (vertex_color_material[mi] != mi) continue;
            Material colored = scene.materials[mi];
            colored.vertex_color = true;
            vertex_color_material[mi] = uint32_t(scene.materials.size());
            scene.materials.push_back(std::move(colored));
        }
    t.normal_uv_set.assign(scene.materials.size(), -1);
    for (size_t i = 0; i < scene.materials.size(); ++i) {
        const Material& m = scene.materials[i];
        if (m.normal_texture.valid()) {
            t.normal_uv_set[i] = int8_t(m.normal_texture.texcoord);
        } else if (m.anisotropy > 0.0f) {
            // KHR_materials_anisotropy needs tangents: without TANGENT (and a normal map) they are
            // generated from the anisotropy texture's UV set, else TEXCOORD_0.
            t.normal_uv_set[i] = int8_t(m.anisotropy_texture.valid() ? m.anisotropy_texture.texcoord : 0);
        }
    }
    return t;
}

}  // namespace orbitrace::gltf_detail
