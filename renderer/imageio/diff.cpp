#include "imageio/diff.h"

#include "core/error.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <cmath>
#include <stdexcept>

namespace orbitrace {
namespace {

// Wraps the pixels without copying; OIIO only reads them here.
OIIO::ImageBuf wrap(const Image& image) {
    const OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::FLOAT);
    return OIIO::ImageBuf(spec, const_cast<float*>(image.pixels.data()));
}

std::size_t count_nonfinite(const OIIO::ImageBuf& image) {
    const auto stats = OIIO::ImageBufAlgo::computePixelStats(image);
    std::size_t n = 0;
    for (size_t c = 0; c < stats.nancount.size(); ++c) n += stats.nancount[c] + stats.infcount[c];
    return n;
}

void check_same_shape(const Image& a, const Image& b) {
    if (a.width != b.width || a.height != b.height || a.channels != b.channels ||
        a.pixels.size() != b.pixels.size())
        throw std::invalid_argument("compare_images: images differ in size or channels");
}

}  // namespace

DiffStats compare_images(const Image& a, const Image& b, double pixel_threshold) {
    check_same_shape(a, b);
    namespace IBA = OIIO::ImageBufAlgo;
    DiffStats stats;
    stats.width = a.width;
    stats.height = a.height;
    stats.channels = a.channels;
    if (a.pixels.empty()) return stats;
    const OIIO::ImageBuf A = wrap(a), B = wrap(b);
    stats.nonfinite_a = count_nonfinite(A);
    stats.nonfinite_b = count_nonfinite(B);

    // OIIO counts a pixel as failing when any of its channels exceeds the threshold, which is
    // exactly "largest channel error > pixel_threshold".
    const IBA::CompareResults r =
        IBA::compare(A, B, float(pixel_threshold), float(pixel_threshold));
    // OIIO 2.4 also sets r.error when pixels fail, so only an error without failures is one.
    if (r.error && r.nfail == 0) throw std::runtime_error("compare_images: " + OIIO::geterror());
    stats.rmse = r.rms_error;
    stats.mae = r.meanerror;
    stats.max_error = r.maxerror;
    stats.max_x = r.maxx;
    stats.max_y = r.maxy;
    stats.max_channel = r.maxc;
    stats.pixels_over = r.nfail;
    stats.fraction_over = double(r.nfail) / (double(a.width) * a.height);

    // relMSE = mean((a - b)^2 / (b^2 + 0.01)), summed in double by computePixelStats.
    const OIIO::ImageBuf d = IBA::sub(A, B);
    const OIIO::ImageBuf rel = IBA::div(IBA::mul(d, d), IBA::add(IBA::mul(B, B), 0.01f));
    const auto rel_stats = IBA::computePixelStats(rel);
    double sum = 0;
    std::size_t count = 0;
    for (size_t c = 0; c < rel_stats.sum.size(); ++c) {
        sum += rel_stats.sum[c];
        count += rel_stats.finitecount[c];
    }
    stats.relmse = count ? sum / double(count) : 0.0;
    // computePixelStats skips non-finite values; make relMSE fail like the others do.
    if (stats.nonfinite_a + stats.nonfinite_b > 0) stats.relmse = HUGE_VAL;
    return stats;
}

void write_diff_png(const std::filesystem::path& file, const Image& a, const Image& b,
                    double scale) {
    check_same_shape(a, b);
    namespace IBA = OIIO::ImageBufAlgo;
    const OIIO::ImageBuf error = IBA::maxchan(IBA::absdiff(wrap(a), wrap(b)));
    if (scale <= 0) {
        const auto s = IBA::computePixelStats(error);
        scale = s.max.empty() ? 0.0 : s.max[0];
    }
    // All-equal images give an all-black map rather than a division by zero.
    const float inv_scale = scale > 0 && std::isfinite(scale) ? float(1.0 / scale) : 0.0f;
    OIIO::ImageBuf normalised = IBA::clamp(IBA::mul(error, inv_scale), 0.0f, 1.0f);
    const OIIO::ImageBuf ramp = IBA::color_map(normalised, 0, "inferno");
    if (ramp.has_error()) throw std::runtime_error("write_diff_png: " + ramp.geterror());
    if (!ramp.write(file.string(), OIIO::TypeDesc::UINT8))
        throw input_error(file.string(), "cannot write diff image: " + ramp.geterror());
}

}  // namespace orbitrace
