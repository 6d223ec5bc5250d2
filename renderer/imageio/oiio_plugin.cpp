#include "imageio/oiio_plugin.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <system_error>
#include <vector>

#ifndef ORBITRACE_OIIO_PLUGIN_NAME
#define ORBITRACE_OIIO_PLUGIN_NAME "liborbitrace_oiio.so"
#endif
#ifndef ORBITRACE_OIIO_PLUGIN_INSTALL_DIR
#define ORBITRACE_OIIO_PLUGIN_INSTALL_DIR "../lib/orbitrace"  // relative to the executable's folder
#endif

namespace orbitrace {
namespace {

std::filesystem::path executable_dir() {
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    return ec ? std::filesystem::path() : exe.parent_path();
}

// The places of oiio_plugin()'s comment, in order. A bare name lets dlopen search the run path.
std::vector<std::string> candidates() {
    if (const char* file = std::getenv("ORBITRACE_OIIO_PLUGIN"); file && *file) return {file};
    std::vector<std::string> paths;
    if (const std::filesystem::path dir = executable_dir(); !dir.empty()) {
        paths.push_back((dir / ORBITRACE_OIIO_PLUGIN_NAME).string());
        paths.push_back((dir / ORBITRACE_OIIO_PLUGIN_INSTALL_DIR / ORBITRACE_OIIO_PLUGIN_NAME)
                            .lexically_normal().string());
    }
    paths.push_back(ORBITRACE_OIIO_PLUGIN_NAME);
#ifdef ORBITRACE_OIIO_PLUGIN_BUILD_PATH
    paths.push_back(ORBITRACE_OIIO_PLUGIN_BUILD_PATH);
#endif
    return paths;
}

const OiioPluginApi* load() {
    std::string tried;
    for (const std::string& path : candidates()) {
        std::string why;
        // Never closed: textures decoded by the plugin are freed by its code.
        if (void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL)) {
            const auto entry = reinterpret_cast<OiioPluginEntry>(::dlsym(handle, ORBITRACE_OIIO_PLUGIN_ENTRY));
            const OiioPluginApi* api = entry ? entry() : nullptr;
            const OiioPluginApi expected{};
            if (api && api->abi == expected.abi && api->image_size == expected.image_size &&
                api->texture_image_size == expected.texture_image_size &&
                api->string_size == expected.string_size)
                return api;
            why = api ? "built for another orbitrace (plugin interface differs)"
                      : "no " ORBITRACE_OIIO_PLUGIN_ENTRY " in it";
        } else {
            const char* error = ::dlerror();
            why = error ? error : "cannot be loaded";
            if (why.rfind(path + ": ", 0) == 0) why.erase(0, path.size() + 2);  // dlerror names it too
        }
        tried += "\n  ";
        tried += path;
        if (path.find('/') == std::string::npos) tried += " (run path, LD_LIBRARY_PATH, system folders)";
        tried += ": ";
        tried += why;
    }
    std::string message = "the OpenImageIO plugin " ORBITRACE_OIIO_PLUGIN_NAME
                          " (needed for PNG / JPEG / HDR images, previews and diff images; EXR-only "
                          "commands run without it) was not found or does not load; tried:";
    message += tried;
    message += "\n  (set ORBITRACE_OIIO_PLUGIN to the plugin file)";
    throw OiioPluginError(message);
}

}  // namespace

const OiioPluginApi& oiio_plugin() {
    static const OiioPluginApi* api = load();  // retried on the next call if it threw
    return *api;
}

}  // namespace orbitrace
