// `orbitrace diff A B`: compares an image with a reference, idiff-style. Prints RMSE, relMSE,
// MAE, max error and the share of outlier pixels; exit 0 pass, 1 fail, 2 unreadable or mismatched.
#include "cli/commands.h"
#include "core/error.h"
#include "imageio/diff.h"
#include "imageio/image.h"

#include <cstdio>
#include <memory>
#include <string>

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
};

std::string shape(const Image& image) {
    return std::to_string(image.width) + "x" + std::to_string(image.height) + " with " +
           std::to_string(image.channels) + (image.channels == 1 ? " channel" : " channels");
}

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

double metric_value(const DiffStats& s, const std::string& metric) {
    if (metric == "relmse") return s.relmse;
    if (metric == "mae") return s.mae;
    if (metric == "max") return s.max_error;
    return s.rmse;
}

int run_diff(const DiffArgs& args) {
    const Image a = read_image(args.a);
    const Image b = read_image(args.b);
    if (a.width != b.width || a.height != b.height || a.channels != b.channels)
        throw input_error("diff " + args.a + " " + args.b, "the images differ in size or channels",
                          shape(b) + " as in " + args.b, shape(a) + " in " + args.a);

    const DiffStats s = compare_images(a, b, args.pixel_threshold);
    const double percent_over = 100.0 * s.fraction_over;
    std::printf("A           %s (%s)\n", args.a.c_str(), shape(a).c_str());
    std::printf("B           %s (reference)\n", args.b.c_str());
    std::printf("RMSE        %.6g\n", s.rmse);
    std::printf("relMSE      %.6g\n", s.relmse);
    std::printf("MAE         %.6g\n", s.mae);
    std::printf("max error   %.6g at pixel (%d, %d), channel %d\n", s.max_error, s.max_x, s.max_y,
                s.max_channel);
    std::printf("outliers    %.4g%% of pixels (%zu of %zu) differ by more than %g\n", percent_over,
                s.pixels_over, size_t(a.width) * size_t(a.height), args.pixel_threshold);
    if (s.nonfinite_a + s.nonfinite_b > 0)
        std::printf("non-finite  %zu values in A, %zu in B\n", s.nonfinite_a, s.nonfinite_b);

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
    commands.push_back({sub, [args]() { return run_diff(*args); }});
}

}  // namespace orbitrace::cli
