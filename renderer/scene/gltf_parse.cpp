// Reading a glTF's files and parsing its container. tinygltf parses the JSON / GLB container and
// resolves buffers through our file callbacks, which read only regular files in the scene's folder;
// its errors are translated into InputErrors that name the place in the file.
#include "scene/gltf_internal.h"

#include "core/json_input.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <limits>
#include <string_view>

namespace orbitrace::gltf_detail {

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

namespace {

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


// A primitive's `indices` taken out of the JSON for tinygltf, put back after it parsed.
struct CompressedIndices {
    size_t mesh, primitive;
    int accessor;
};

// tinygltf 2.7 without Draco support refuses a primitive whose indices accessor has no bufferView
// (KHR_draco_mesh_compression leaves it out) and a buffer without a URI (EXT_meshopt_compression's
// fallback buffer). For files that use those extensions the JSON is rewritten before tinygltf sees
// it: such indices are removed (and returned, to be restored), and a fallback buffer without a URI
// becomes 4 zero bytes (its views are replaced by decoded ones; any other view on it then fails
// the usual range check). Every other file is parsed as it is.
std::optional<std::vector<uint8_t>> compressed_for_tinygltf(std::span<const uint8_t> bytes, std::string_view json_text,
                                                            bool is_glb, std::vector<CompressedIndices>* indices) {
    if (json_text.find("KHR_draco_mesh_compression") == std::string_view::npos &&
        json_text.find("EXT_meshopt_compression") == std::string_view::npos)
        return std::nullopt;
    nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, /*allow_exceptions=*/false);
    if (!doc.is_object()) return std::nullopt;  // tinygltf reports it
    bool changed = false;
    if (auto meshes = doc.find("meshes"); meshes != doc.end() && meshes->is_array())
        for (size_t m = 0; m < meshes->size(); ++m) {
            nlohmann::json& mesh = (*meshes)[m];
            if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
            for (size_t p = 0; p < mesh["primitives"].size(); ++p) {
                nlohmann::json& prim = mesh["primitives"][p];
                if (!prim.is_object() || !prim.contains("extensions") || !prim["extensions"].is_object() ||
                    !prim["extensions"].contains("KHR_draco_mesh_compression") || !prim.contains("indices") ||
                    !prim["indices"].is_number_integer())
                    continue;
                const int64_t a = prim["indices"].get<int64_t>();
                if (a < 0 || a > std::numeric_limits<int>::max()) continue;
                indices->push_back({m, p, int(a)});
                prim.erase("indices");
                changed = true;
            }
        }
    if (auto buffers = doc.find("buffers"); buffers != doc.end() && buffers->is_array())
        for (nlohmann::json& b : *buffers) {
            if (!b.is_object() || b.contains("uri") || !b.contains("extensions") || !b["extensions"].is_object()) continue;
            const nlohmann::json& e = b["extensions"];
            if (!e.contains("EXT_meshopt_compression") || !e["EXT_meshopt_compression"].is_object() ||
                e["EXT_meshopt_compression"].value("fallback", false) != true)
                continue;
            b["uri"] = "data:application/octet-stream;base64,AAAAAA==";
            b["byteLength"] = 4;
            changed = true;
        }
    if (!changed) return std::nullopt;
    std::string text = doc.dump();
    if (!is_glb) return std::vector<uint8_t>(text.begin(), text.end());
    // A GLB: header, the new JSON chunk (padded with spaces to 4 bytes), then the original chunks.
    if (bytes.size() < 20) return std::nullopt;
    uint32_t json_length = 0;
    std::memcpy(&json_length, bytes.data() + 12, 4);
    const size_t rest_at = 20 + size_t(json_length);
    if (rest_at > bytes.size()) return std::nullopt;
    while (text.size() % 4) text += ' ';
    std::vector<uint8_t> out(12);
    std::memcpy(out.data(), bytes.data(), 8);
    auto put32 = [&](uint32_t v) { const size_t at = out.size(); out.resize(at + 4); std::memcpy(out.data() + at, &v, 4); };
    put32(0);  // total length, set below
    put32(uint32_t(text.size()));
    put32(0x4E4F534Au);  // "JSON"
    out.insert(out.end(), text.begin(), text.end());
    out.insert(out.end(), bytes.begin() + rest_at, bytes.end());
    const uint32_t total = uint32_t(out.size());
    std::memcpy(out.data() + 8, &total, 4);
    return out;
}

}  // namespace

std::string parse_gltf(std::span<const uint8_t> bytes, const fs::path& base_dir, const std::string& fname,
                       const LoadOptions& options, tinygltf::Model& model, ImageCache& images) {
    tinygltf::TinyGLTF loader;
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
    // tinygltf (Debian's, built without Draco) refuses what the compression extensions leave out:
    // the JSON is adjusted for it first (see compressed_for_tinygltf), the original bytes are
    // what the content hash sees.
    std::vector<CompressedIndices> draco_indices;
    const std::optional<std::vector<uint8_t>> adjusted = compressed_for_tinygltf(bytes, json_text, is_glb, &draco_indices);
    const std::span<const uint8_t> input = adjusted ? std::span<const uint8_t>(*adjusted) : bytes;
    if (is_glb) ok = loader.LoadBinaryFromMemory(&model, &err, &warn, input.data(), unsigned(input.size()), base);
    else ok = loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(input.data()), unsigned(input.size()), base);
    for (const CompressedIndices& c : draco_indices)
        if (ok && c.mesh < model.meshes.size() && c.primitive < model.meshes[c.mesh].primitives.size())
            model.meshes[c.mesh].primitives[c.primitive].indices = c.accessor;
    if (!uris.refusals.empty()) {
        const UriPolicy::Refusal& r = uris.refusals.front();
        const std::string place = uri_place(json_text, r.uri);
        throw input_error(place.empty() ? fname : fname + ":" + place, r.what, r.expected, r.found);
    }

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
                if (e.is_string() && !gltf_extension_supported(e.get<std::string>()))
                    model.extensionsRequired.push_back(e.get<std::string>());
        check_required_extensions(fname, model);
        std::string msg = err.empty() ? "cannot parse glTF" : err;
        while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
        throw input_error(fname, msg);
    }
    return warn;
}

// tinygltf reports images it could not find as warnings; they are repeated by our own texture
// warnings with context, so only the rest is passed on.
void pass_on_warnings(Context& ctx, const std::string& warn) {
    size_t start = 0;
    while (start < warn.size()) {
        size_t end = warn.find('\n', start);
        if (end == std::string::npos) end = warn.size();
        const std::string line = warn.substr(start, end - start);
        const bool image_noise = line.rfind("File not found", 0) == 0 || line.rfind("Failed to load external 'uri' for image", 0) == 0;
        if (!line.empty() && !image_noise) ctx.warn_once(line);
        start = end + 1;
    }
}

}  // namespace orbitrace::gltf_detail
