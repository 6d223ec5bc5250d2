// A frame's fingerprint: what made its pixels, stored in its header and compared on resume.
#include "sequence/sequence.h"

#include "core/hash.h"

#include <algorithm>
#include <sstream>

namespace orbitrace {

namespace {

// "a=1;b=2" -> {{"a", "1"}, {"b", "2"}}, in the string's order.
std::vector<std::pair<std::string, std::string>> split_settings(const std::string& s) {
    std::vector<std::pair<std::string, std::string>> out;
    std::stringstream ss(s);
    for (std::string item; std::getline(ss, item, ';');) {
        const size_t eq = item.find('=');
        out.emplace_back(item.substr(0, eq), eq == std::string::npos ? std::string() : item.substr(eq + 1));
    }
    return out;
}

const std::string* find_setting(const std::vector<std::pair<std::string, std::string>>& settings, const std::string& key) {
    for (const auto& [k, v] : settings)
        if (k == key) return &v;
    return nullptr;
}

}  // namespace

bool revision_changes_frames(int revision, const std::string& settings) {
    const auto parts = split_settings(settings);
    const std::string* aovs = find_setting(parts, "aovs");
    std::vector<std::string> layers;
    if (aovs) {
        std::stringstream ss(*aovs);
        for (std::string name; std::getline(ss, name, ',');) layers.push_back(name);
    }
    const auto has = [&](const char* name) { return std::find(layers.begin(), layers.end(), name) != layers.end(); };
    switch (revision) {
        case 3:  // the albedo AOV, the denoiser's features (written with halves) and every denoised beauty
            return has("albedo") || has("halves") || find_setting(parts, "denoise") != nullptr;
        default:  // 2 (the light tree: every beauty), and any revision this build does not know
            return true;
    }
}

std::string Fingerprint::digest() const {
    ContentHash h;
    h.add(scene).add(camera).add(environment).add(settings).add(version);
    if (image_revision != 1) h.add(uint64_t(image_revision));  // revision 1: the digest before the number existed
    return h.hex();
}

std::vector<std::pair<std::string, std::string>> Fingerprint::attributes() const {
    return {{"fingerprint", digest()}, {"sceneHash", scene}, {"camera", camera},
            {"environment", environment}, {"settings", settings},
            {"imageRevision", std::to_string(image_revision)}};  // orbitrace:version is written for every frame
}

std::optional<Fingerprint> Fingerprint::from_header(const ExrImage& image) {
    auto text = [&](const char* key) -> std::optional<std::string> {
        const ExrAttributeValue* v = image.find_attribute(std::string("orbitrace:") + key);
        if (!v || !std::holds_alternative<std::string>(*v)) return std::nullopt;
        return std::get<std::string>(*v);
    };
    Fingerprint fp;
    const auto digest = text("fingerprint"), scene = text("sceneHash"), camera = text("camera"),
               env = text("environment"), settings = text("settings"), version = text("version");
    if (!digest || !scene || !camera || !env || !settings || !version) return std::nullopt;
    if (const auto revision = text("imageRevision")) {
        // A positive decimal number, or the header is not one orbitrace wrote.
        if (revision->empty() || revision->size() > 9 || revision->find_first_not_of("0123456789") != std::string::npos)
            return std::nullopt;
        fp.image_revision = std::stoi(*revision);
        if (fp.image_revision < 1) return std::nullopt;
    } else {
        fp.image_revision = 1;  // a build before orbitrace:imageRevision
    }
    fp.scene = *scene;
    fp.camera = *camera;
    fp.environment = *env;
    fp.settings = *settings;
    fp.version = *version;
    if (fp.digest() != *digest) return std::nullopt;  // edited by hand: not to be trusted
    return fp;
}

bool Fingerprint::same_pixels_as(const Fingerprint& before) const {
    if (before.digest() == digest()) return true;
    if (before.image_revision >= image_revision || before.scene != scene || before.camera != camera ||
        before.environment != environment || before.settings != settings || before.version != version)
        return false;
    for (int r = before.image_revision + 1; r <= image_revision; ++r)
        if (revision_changes_frames(r, settings)) return false;
    return true;
}

std::string Fingerprint::differences_from(const Fingerprint& before) const {
    std::vector<std::string> d;
    if (scene != before.scene) d.push_back("the scene's content");
    if (camera != before.camera)
        d.push_back(camera.rfind("path ", 0) == 0 && before.camera.rfind("path ", 0) == 0
                        ? "the camera path's content" : "the camera ('" + before.camera + "' -> '" + camera + "')");
    if (environment != before.environment) d.push_back("the environment ('" + before.environment + "' -> '" + environment + "')");
    const auto now = split_settings(settings), then = split_settings(before.settings);
    for (const auto& [key, value] : now) {
        const std::string* old = find_setting(then, key);
        if (!old || *old != value)
            d.push_back(key + " " + (!old ? "unset" : old->empty() ? "none" : *old) + " -> " + (value.empty() ? "none" : value));
    }
    for (const auto& [key, value] : then)
        if (!find_setting(now, key)) d.push_back(key + " " + value + " -> unset");
    if (version != before.version) d.push_back("orbitrace version " + before.version + " -> " + version);
    if (image_revision != before.image_revision)
        d.push_back("orbitrace's image revision " + std::to_string(before.image_revision) + " -> " + std::to_string(image_revision) +
                    " (a build that renders these inputs differently)");
    std::string out;
    for (const std::string& s : d) out += (out.empty() ? "" : ", ") + s;
    return out;
}

}  // namespace orbitrace
