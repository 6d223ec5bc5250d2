// The boundary between the imageio module and liborbitrace_oiio.so, the plugin that holds every
// use of OpenImageIO (imageio/oiio/oiio_plugin.cpp). Debian's OpenImageIO pulls in ~260 shared
// libraries whose loading dominated the start-up of every command (issue 23), so it is loaded
// with dlopen on the first call that needs it (a PNG / JPEG texture, a non-EXR image, a preview,
// a diff PNG) and never by commands that only read and write EXR (OpenEXR, linked directly).
//
// The plugin is built from the same tree by the same compiler, so the table passes C++ types;
// `abi` and the sizes below refuse a plugin from another build. No exception crosses the
// boundary: the plugin returns the kind and message of what it caught and oiio_call rethrows
// the same type on this side.
#pragma once

#include "imageio/image.h"
#include "imageio/texture_image.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace orbitrace {

// What a plugin function caught, rethrown as that type by the caller.
struct OiioStatus {
    enum Kind { kOk, kInputError, kImageTooLarge, kInvalidArgument, kRuntimeError };
    Kind kind = kOk;
    std::string message;
};

struct OiioPluginApi {
    static constexpr int kAbi = 2;  // bump whenever a signature or a layout below changes (2: rgba8 in blocks)
    int abi = kAbi;
    size_t image_size = sizeof(Image);
    size_t texture_image_size = sizeof(TextureImage);
    size_t string_size = sizeof(std::string);

    void (*read_image)(const std::filesystem::path& file, Image& out, OiioStatus& status);
    void (*read_image_memory)(std::span<const uint8_t> bytes, const std::string& name, Image& out,
                              OiioStatus& status);
    void (*read_texture_memory)(std::span<const uint8_t> bytes, const std::string& name,
                                TextureImage& out, OiioStatus& status);
    // Filtered resize of linear pixels to width x height (OIIO's default filter).
    void (*resize)(const Image& in, int width, int height, Image& out, OiioStatus& status);
    void (*write_png)(const std::filesystem::path& file, const Image& display, OiioStatus& status);
    void (*write_diff_png)(const std::filesystem::path& file, const Image& a, const Image& b,
                           double scale, OiioStatus& status);
    // An animated GIF writer (imageio/preview.h's GifWriter): an opaque handle.
    void* (*gif_open)(const std::filesystem::path& file, int width, int height, int frame_count,
                      double fps, OiioStatus& status);
    void (*gif_add_frame)(void* gif, const Image& display, OiioStatus& status);
    void (*gif_close)(void* gif, OiioStatus& status);
    void (*gif_destroy)(void* gif);
};

// The plugin's one exported symbol.
#define ORBITRACE_OIIO_PLUGIN_ENTRY "orbitrace_oiio_plugin_v1"
using OiioPluginEntry = const OiioPluginApi* (*)();

// Raised when the plugin is needed but cannot be found or loaded: not an InputError, since no
// input is wrong (and callers that tolerate an undecodable texture must not swallow it).
class OiioPluginError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// The plugin, loaded on the first call (thread-safe). Searched, first found wins:
//  1. $ORBITRACE_OIIO_PLUGIN, the plugin file, when set (then nothing else is tried);
//  2. liborbitrace_oiio.so beside the executable (the build tree's build/orbitrace);
//  3. <executable's dir>/../lib/orbitrace/ (an installed bin/orbitrace, wherever the tree moved);
//  4. the bare name, through the executable's run path and LD_LIBRARY_PATH (programs linking the
//     installed orbitrace::orbitrace get a run path to <prefix>/lib/orbitrace from its CMake
//     package);
//  5. the build tree's plugin, where this library was built (test programs in build/tests/).
// Throws OiioPluginError naming every path tried and why each failed.
const OiioPluginApi& oiio_plugin();

// Calls fn(args..., status) and rethrows what the plugin reported.
template <class Fn, class... Args>
auto oiio_call(Fn fn, Args&&... args) {
    OiioStatus status;
    auto rethrow = [&status] {
        switch (status.kind) {
            case OiioStatus::kOk: return;
            case OiioStatus::kInputError: throw InputError(status.message);
            case OiioStatus::kImageTooLarge: throw ImageTooLarge(status.message);
            case OiioStatus::kInvalidArgument: throw std::invalid_argument(status.message);
            case OiioStatus::kRuntimeError: throw std::runtime_error(status.message);
        }
    };
    if constexpr (std::is_void_v<decltype(fn(std::forward<Args>(args)..., status))>) {
        fn(std::forward<Args>(args)..., status);
        rethrow();
    } else {
        auto result = fn(std::forward<Args>(args)..., status);
        rethrow();
        return result;
    }
}

}  // namespace orbitrace
