// `orbitrace diff A B`: compares an image with a reference, idiff-style. Prints RMSE, relMSE,
// MAE, PSNR, FLIP, max error and the share of outlier pixels over the chosen channels (default:
// the beauty); exit 0 pass, 1 fail, 2 unreadable or mismatched.
#include "cli/commands.h"
#include "core/error.h"
#include "core/numbers.h"
#include "imageio/diff.h"
#include "imageio/flip.h"
#include "imageio/image.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

namespace orbitrace::cli {
namespace {

struct DiffArgs {
    std::string a, b;              // B is the reference (relMSE divides by it)
    std::string metric = "rmse";   // which statistic --threshold applies to
    double threshold = 0.0;        // pass if metric <= threshold; 0: identical only
    double pixel_threshold = 0.0;  // a pixel is an outlier if its largest channel error exceeds this
    double fail_percent = 100.0;   // fail if more than this % of pixels are outliers
    std::string out;               // optional false-colour diff PNG
    double scale = 0.0;            // error shown as the brightest colour in --out; 0: the max
    std::string channels;          // "R,G,B,A" (names within --layer); empty: all of the layer's
    std::string layer;             // "" = the beauty; albedo, normal, depth, position, noisy
    std::optional<double> psnr_min;  // also fail if PSNR < this (dB)
    std::optional<double> flip_max;  // also fail if the mean FLIP > this
    double ppd = kFlipPixelsPerDegree;
};

std::string shape(const ExrImage& image) {
    const size_t n = channel_names(image).size();
    return std::to_string(image.width) + "x" + std::to_string(image.height) + " with " +
           std::to_string(n) + (n == 1 ? " channel" : " channels");
}

std::vector<std::string> split_commas(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(item);
    return out;
}

std::string join(const std::vector<std::string>& v) {
    std::string out;
    for (const std::string& s : v) out += (out.empty() ? "" : ",") + s;
    return out;
}

// The full channel names to compare. Explicit --channels must exist in both images (else an
// InputError naming the file); without them it is the layer's channels that both images have,
// so a frame with AOVs compares with one without, and RGBA with RGB on R, G, B.
std::vector<std::string> chosen_channels(const DiffArgs& args, const ExrImage& a, const ExrImage& b) {
    const std::string prefix = args.layer.empty() ? "" : args.layer + ".";
    std::vector<std::string> names;
    if (!args.channels.empty()) {
        for (const std::string& c : split_commas(args.channels)) {
            if (c.empty() || c.find('.') != std::string::npos)
                throw input_error("--channels " + args.channels, "bad channel name '" + c + "'",
                                  "names within the layer separated by commas, e.g. R,G,B,A or --layer depth --channels Z");
            names.push_back(prefix + c);
        }
        return names;
    }
    const ExrLayer* la = a.find_layer(args.layer);
    const ExrLayer* lb = b.find_layer(args.layer);
    const std::string layer_name = args.layer.empty() ? std::string("main") : args.layer;
    for (const auto& [layer, image, file] : {std::tuple{la, &a, &args.a}, std::tuple{lb, &b, &args.b}})
        if (!layer)
            throw input_error(*file, "no layer '" + layer_name + "'", "one of the image's layers",
                              "channels " + join(channel_names(*image)));
    for (const std::string& c : la->channels)
        if (std::find(lb->channels.begin(), lb->channels.end(), c) != lb->channels.end()) names.push_back(prefix + c);
    if (names.empty())
        throw input_error("diff " + args.a + " " + args.b, "no channel of the layer is in both images",
                          "channels " + join(channel_names(a)) + " as in " + args.a,
                          join(channel_names(b)) + " in " + args.b);
    return names;
}

// FLIP needs colour: the first three compared channels must be a layer's R, G, B.
bool is_colour(const std::vector<std::string>& names) {
    if (names.size() < 3) return false;
    const char* rgb[] = {"R", "G", "B"};
    for (int i = 0; i < 3; ++i) {
        const size_t dot = names[i].rfind('.');
        const std::string c = dot == std::string::npos ? names[i] : names[i].substr(dot + 1);
        if (c != rgb[i] || names[i].substr(0, names[i].size() - 1) != names[0].substr(0, names[0].size() - 1))
            return false;
    }
    return true;
}

std::string num(double v) { return format_number(v, 6); }

double metric_value(const DiffStats& s, const std::string& metric) {
    if (metric == "relmse") return s.relmse;
    if (metric == "mae") return s.mae;
    if (metric == "max") return s.max_error;
    return s.rmse;
}

int run_diff(const DiffArgs& args) {
    const ExrImage file_a = read_image_layers(args.a);
    const ExrImage file_b = read_image_layers(args.b);
    if (file_a.width != file_b.width || file_a.height != file_b.height)
        throw input_error("diff " + args.a + " " + args.b, "the images differ in size",
                          shape(file_b) + " as in " + args.b, shape(file_a) + " in " + args.a);
    const std::vector<std::string> names = chosen_channels(args, file_a, file_b);
    const Image a = extract_channels(file_a, names, args.a);
    const Image b = extract_channels(file_b, names, args.b);
    const bool colour = is_colour(names);
    if (args.flip_max && !colour)
        throw input_error("--flip-max", "FLIP needs colour channels", "compared channels R,G,B of a layer",
                          join(names));

    const DiffStats s = compare_images(a, b, args.pixel_threshold);
    std::optional<FlipResult> flip;
    if (colour) {
        flip = flip_ldr(a, b, args.ppd);
        if (s.nonfinite_mismatch) flip->mean = flip->max = HUGE_VAL;  // as every other metric
    }
    const double percent_over = 100.0 * s.fraction_over;
    std::printf("A           %s (%s)\n", args.a.c_str(), shape(file_a).c_str());
    std::printf("B           %s (reference, %s)\n", args.b.c_str(), shape(file_b).c_str());
    std::printf("channels    %s\n", join(names).c_str());
    std::printf("RMSE        %.6g\n", s.rmse);
    std::printf("relMSE      %.6g\n", s.relmse);
    std::printf("MAE         %.6g\n", s.mae);
    if (std::isinf(s.psnr) && s.psnr > 0) std::printf("PSNR        inf dB (identical)\n");
    else std::printf("PSNR        %.4f dB\n", s.psnr);
    if (flip) std::printf("FLIP        %.6g mean, %.6g max (LDR, %.4g pixels per degree)\n", flip->mean, flip->max, args.ppd);
    else std::printf("FLIP        not computed: the channels are not R, G, B colour\n");
    std::printf("max error   %.6g at pixel (%d, %d), channel %d\n", s.max_error, s.max_x, s.max_y,
                s.max_channel);
    std::printf("outliers    %.4g%% of pixels (%zu of %zu) differ by more than %g\n", percent_over,
                s.pixels_over, size_t(a.width) * size_t(a.height), args.pixel_threshold);
    if (s.nonfinite_a + s.nonfinite_b > 0)
        std::printf("non-finite  %zu values in A, %zu in B; %zu differ (a NaN, or an infinity only one image has)\n",
                    s.nonfinite_a, s.nonfinite_b, s.nonfinite_mismatch);

    if (!args.out.empty()) {
        write_diff_png(args.out, a, b, args.scale);
        std::printf("diff image  %s\n", args.out.c_str());
    }

    const double value = metric_value(s, args.metric);
    std::string failure;
    if (!(value <= args.threshold))  // also catches NaN
        failure = args.metric + " " + num(value) + " > threshold " + num(args.threshold);
    else if (percent_over > args.fail_percent)
        failure = num(percent_over) + "% of pixels differ by more than " +
                  num(args.pixel_threshold) + " (allowed " + num(args.fail_percent) + "%)";
    else if (args.psnr_min && !(s.psnr >= *args.psnr_min))
        failure = "PSNR " + num(s.psnr) + " dB < minimum " + num(*args.psnr_min) + " dB";
    else if (args.flip_max && !(flip->mean <= *args.flip_max))
        failure = "FLIP " + num(flip->mean) + " > maximum " + num(*args.flip_max);
    if (failure.empty()) std::printf("result      PASS\n");
    else std::printf("result      FAIL: %s\n", failure.c_str());
    std::fflush(stdout);
    return failure.empty() ? kExitOk : kExitCheckFailed;
}

}  // namespace

void add_diff_command(CLI::App& app, CommandList& commands) {
    CLI::App* sub = app.add_subcommand(
        "diff", "Compare image A with reference B (any OIIO format, typically EXR frames)");
    auto args = std::make_shared<DiffArgs>();
    sub->add_option("a", args->a, "Image to check")->required();
    sub->add_option("b", args->b, "Reference image")->required();
    sub->add_option("--metric", args->metric,
                    "Statistic compared with --threshold: rmse, relmse = mean (a-b)^2/(b^2+0.01), "
                    "mae or max")
        ->check(CLI::IsMember({"rmse", "relmse", "mae", "max"}))
        ->capture_default_str();
    sub->add_option("--threshold", args->threshold, "Pass if the metric is <= this")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    sub->add_option("--pixel-threshold", args->pixel_threshold,
                    "A pixel is an outlier if any channel differs by more than this")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    sub->add_option("--fail-percent", args->fail_percent,
                    "Fail if more than this percentage of pixels are outliers")
        ->check(CLI::Range(0.0, 100.0))
        ->capture_default_str();
    sub->add_option("--out", args->out, "Write a false-colour PNG of the per-pixel error");
    sub->add_option("--scale", args->scale,
                    "Error drawn brightest in --out (0: the largest error in the image)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    sub->add_option("--channels", args->channels,
                    "Channels to compare, comma-separated, within --layer (default: all of the layer's "
                    "that both images have)");
    sub->add_option("--layer", args->layer, "Compare this AOV layer instead of the beauty")
        ->check(CLI::IsMember({"albedo", "normal", "depth", "position", "noisy"}));
    sub->add_option("--psnr-min", args->psnr_min, "Also fail if the PSNR (peak 1) is below this, in dB");
    sub->add_option("--flip-max", args->flip_max, "Also fail if the mean LDR-FLIP is above this (0 to 1)")
        ->check(CLI::Range(0.0, 1.0));
    sub->add_option("--ppd", args->ppd, "FLIP's observer: pixels per degree of visual angle")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    commands.push_back({sub, [args]() { return run_diff(*args); }});
}

}  // namespace orbitrace::cli
