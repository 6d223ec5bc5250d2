// EXT_texture_webp: a texture whose image is WebP, named by the extension (no core `source`).
#include "scene/gltf_loader.h"

#include <gtest/gtest.h>

namespace orbitrace {
namespace {

// A 4x4 WebP of sRGB (204, 52, 26), made with `oiiotool --pattern constant:color=0.8,0.2,0.1 4x4 3 -d uint8`.
const std::string kOrangeWebp =
    "data:application/octet-stream;base64,UklGRkIAAABXRUJQVlA4IDYAAABQAgCdASoEAAQAAAAAJaACdLoB+AH6AfwAB5AA/v6UgH/4RirilL//CMv/9cpMd1pC//rewAA=";

TEST(WebP, TheExtensionsSourceIsDecoded) {
    const std::string json = R"({"asset": {"version": "2.0"}, "extensionsUsed": ["EXT_texture_webp"],
      "extensionsRequired": ["EXT_texture_webp"], "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
      "textures": [{"extensions": {"EXT_texture_webp": {"source": 0}}}],
      "images": [{"uri": ")" + kOrangeWebp + R"("}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
      "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";
    std::vector<std::string> w;
    LoadOptions opt;
    opt.warn = [&w](const std::string& m) { w.push_back(m); };
    const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(json.data()), json.size());
    const Scene s = load_gltf_memory(bytes, {}, "webp.gltf", opt);
    EXPECT_TRUE(w.empty()) << w.front();
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].width, 4);
    EXPECT_EQ(s.materials[0].base_color_texture.texture, 0);
    const vec4 t = s.textures[0].texel(1, 1);  // texel 5 of the 4-wide image
    EXPECT_NEAR(t.r, 0.6038f, 0.02f);  // sRGB 204 / 255, made linear
    EXPECT_NEAR(t.g, 0.0343f, 0.01f);
    EXPECT_NEAR(t.b, 0.0103f, 0.01f);
}

}  // namespace
}  // namespace orbitrace
