#include "imageio/diff.h"

#include "core/error.h"

#include "imageio/oiio_plugin.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

namespace orbitrace {
namespace {

void check_same_shape(const Image& a, const Image& b) {
    if (a.width != b.width || a.height != b.height || a.channels != b.channels ||
        a.pixels.size() != b.pixels.size())
        throw std::invalid_argument("compare_images: images differ in size or channels");
}

}  // namespace

double rel_mse(const std::vector<vec3>& x, const std::vector<vec3>& ref) {
    auto image = [](const std::vector<vec3>& v) {
        Image im{int(v.size()), 1, 3, {}};
        im.pixels.reserve(v.size() * 3);
        for (const vec3& p : v) im.pixels.insert(im.pixels.end(), {p.x, p.y, p.z});
        return im;
    };
    return compare_images(image(x), image(ref), 0.0).relmse;
}

DiffStats compare_images(const Image& a, const Image& b, double pixel_threshold) {
    check_same_shape(a, b);
    DiffStats stats;
    stats.width = a.width;
    stats.height = a.height;
    stats.channels = a.channels;
    if (a.pixels.empty()) return stats;

    // One pass in double. OIIO's compare was used before, but it lets a single NaN or Inf
    // through under rmse / mae (issue 21) and calls equal infinities infinitely different.
    double sum_sq = 0.0, sum_abs = 0.0, sum_rel = 0.0;
    bool first = true;
    const size_t pixels = size_t(a.width) * a.height;
    const int n = a.channels;
    for (size_t p = 0; p < pixels; ++p) {
        double pixel_max = 0.0;
        bool pixel_mismatch = false;
        for (int c = 0; c < n; ++c) {
            const float va = a.pixels[p * n + c], vb = b.pixels[p * n + c];
            stats.nonfinite_a += !std::isfinite(va);
            stats.nonfinite_b += !std::isfinite(vb);
            double e;
            if (std::isfinite(va) && std::isfinite(vb)) {
                e = std::abs(double(va) - double(vb));
                sum_sq += e * e;
                sum_abs += e;
                sum_rel += e * e / (double(vb) * vb + 0.01);
            } else if (va == vb) {
                e = 0.0;  // the same infinity: depth's "nothing hit" in both images
            } else {
                ++stats.nonfinite_mismatch;
                pixel_mismatch = true;
                e = HUGE_VAL;
            }
            if (first || e > stats.max_error) {
                stats.max_error = e;
                stats.max_x = int(p % size_t(a.width));
                stats.max_y = int(p / size_t(a.width));
                stats.max_channel = c;
                first = false;
            }
            pixel_max = std::max(pixel_max, e);
        }
        if (pixel_mismatch || pixel_max > pixel_threshold) ++stats.pixels_over;
    }
    const double count = double(pixels) * n;
    const double mse = sum_sq / count;
    stats.rmse = std::sqrt(mse);
    stats.mae = sum_abs / count;
    stats.relmse = sum_rel / count;
    stats.psnr = mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : HUGE_VAL;
    if (stats.nonfinite_mismatch > 0) {
        stats.rmse = stats.mae = stats.relmse = stats.max_error = HUGE_VAL;
        stats.psnr = -HUGE_VAL;
    }
    stats.fraction_over = double(stats.pixels_over) / double(pixels);
    return stats;
}

ExrImage read_image_layers(const std::filesystem::path& file) {
    std::string ext = file.extension().string();
    for (char& ch : ext) ch = char(std::tolower((unsigned char)ch));
    std::error_code ec;
    if (ext == ".exr" && !std::filesystem::exists(file, ec))  // read_image's wording, whatever the format
        throw input_error(file.string(), "image file does not exist");
    if (ext == ".exr") return read_exr(file);
    Image image = read_image(file);
    static const std::vector<std::vector<std::string>> names_by_count = {
        {"Y"}, {"Y", "A"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
    ExrImage out;
    out.width = image.width;
    out.height = image.height;
    std::vector<std::string> names;
    if (image.channels >= 1 && image.channels <= 4) names = names_by_count[size_t(image.channels) - 1];
    else
        for (int c = 0; c < image.channels; ++c) {
            std::string name = "C";  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "C" + s
            name += std::to_string(c);
            names.push_back(name);
        }
    out.layers.push_back({"", std::move(names), std::move(image.pixels)});
    return out;
}

std::vector<std::string> channel_names(const ExrImage& image) {
    std::vector<std::string> out;
    for (const ExrLayer& layer : image.layers)
        for (const std::string& c : layer.channels) out.push_back(layer.name.empty() ? c : layer.name + "." + c);
    return out;
}

Image extract_channels(const ExrImage& image, const std::vector<std::string>& names, const std::string& file) {
    struct Source {
        const ExrLayer* layer;
        size_t channel;
    };
    std::vector<Source> sources;
    for (const std::string& name : names) {
        const size_t dot = name.rfind('.');
        const std::string layer_name = dot == std::string::npos ? "" : name.substr(0, dot);
        const std::string channel = dot == std::string::npos ? name : name.substr(dot + 1);
        const ExrLayer* layer = image.find_layer(layer_name);
        const auto it = layer ? std::find(layer->channels.begin(), layer->channels.end(), channel)
                              : std::vector<std::string>::const_iterator{};
        if (!layer || it == layer->channels.end()) {
            std::string have;
            for (const std::string& c : channel_names(image)) have += (have.empty() ? "" : ",") + c;
            throw input_error(file, "no channel " + name, "a channel of the image", "channels " + have);
        }
        sources.push_back({layer, size_t(it - layer->channels.begin())});
    }
    Image out;
    out.width = image.width;
    out.height = image.height;
    out.channels = int(names.size());
    const size_t pixels = size_t(image.width) * image.height;
    out.pixels.resize(pixels * names.size());
    for (size_t p = 0; p < pixels; ++p)
        for (size_t i = 0; i < sources.size(); ++i) {
            const ExrLayer& l = *sources[i].layer;
            out.pixels[p * names.size() + i] = l.pixels[p * l.channels.size() + sources[i].channel];
        }
    return out;
}

void write_diff_png(const std::filesystem::path& file, const Image& a, const Image& b,
                    double scale) {
    check_same_shape(a, b);
    oiio_call(oiio_plugin().write_diff_png, file, a, b, scale);
}

}  // namespace orbitrace
