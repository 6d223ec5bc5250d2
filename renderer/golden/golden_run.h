// Running golden cases as a library: each case is rendered in memory exactly as `orbitrace render`
// would (prepare_sequence validates it; one scene load and BVH per case), then compared with its
// references (check), written as the new references (update), or rendered with two seeds to
// measure the noise the thresholds are made from (measure). `orbitrace golden` is these three
// functions plus printing; a user's own C++ CI can call them the same way.
#pragma once

#include "golden/golden.h"
#include "golden/golden_report.h"
#include "imageio/exr.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace orbitrace {

struct SequenceSpec;

struct GoldenOptions {
    std::filesystem::path references;  // folder of the reference EXRs (empty: the manifest's folder)
    std::vector<std::string> cases;    // only these cases (empty: all); an unknown name is an InputError
    std::optional<uint32_t> seed;      // replaces every case's seed (noise measurement, seed tolerance)
    int threads = 0;                   // 0 = all cores
    std::filesystem::path cache_dir;   // decoded textures and processed meshes reused across processes (SequenceSpec::cache_dir); empty: none
};

// The cases `names` selects (all when empty), in manifest order. InputError for a name the
// manifest does not have, listing the names it has.
std::vector<const GoldenCase*> select_golden_cases(const GoldenManifest& m, const std::vector<std::string>& names);

// Where the references are: options.references (InputError if it is not a folder) or the manifest's.
std::filesystem::path golden_reference_dir(const GoldenManifest& m, const GoldenOptions& options);

// The case as a sequence with no output: a golden frame is made in memory.
SequenceSpec golden_sequence_spec(const GoldenManifest& m, const GoldenCase& c, const GoldenOptions& options);

// Renders each of the case's frames in order and hands it over as a complete EXR frame (camera
// attributes included; no render time or date, so references are byte-stable) with its render
// time. InputError for a frame beyond the case's path, and whatever prepare_sequence throws.
using GoldenFrameSink = std::function<void(int frame, ExrImage&& image, double seconds)>;
void render_golden_case(const GoldenManifest& m, const GoldenCase& c, const GoldenOptions& options,
                        const GoldenFrameSink& on_frame);

// `orbitrace golden check DIR --case NAME [--references R] [--seed S]`: what a report prints
// so that one case can be reproduced alone.
std::string golden_reproduce_command(const GoldenManifest& m, const GoldenCase& c, const GoldenOptions& options);

struct GoldenCheckOptions : GoldenOptions {
    std::filesystem::path failures;  // artifacts of failed frames (empty: <manifest folder>/failures)
    std::filesystem::path previews;  // if not empty: previews of every frame here (an HTML report's folder)
};

// Checks every selected frame against its reference. Before rendering anything: InputError if a
// reference is missing (naming the first and how many more, and `orbitrace golden update`), and
// the artifacts an earlier failure of a checked frame left in `failures` (and `previews`) are
// removed, so a frame that passes has none. A failing frame writes write_golden_failure's files.
// on_frame, if set, is called after each frame with its result and, when it failed, its artifacts.
struct GoldenCheckCallbacks {
    std::function<void(const GoldenCase&)> case_started;
    std::function<void(const GoldenCase&, const GoldenFrameResult&, const GoldenArtifacts* failure)> frame_done;
};
GoldenRun check_goldens(const GoldenManifest& m, const GoldenCheckOptions& options, const GoldenCheckCallbacks& callbacks = {});

// One reference written by update_goldens.
struct GoldenReferenceWrite {
    const GoldenCase* c = nullptr;
    int frame = 0;
    std::filesystem::path file;
    std::string change;    // "new", "rmse/4 0.0012 vs the old reference", "size changed", ...
    bool float32 = false;  // radiance beyond half's range: stored as float instead of half
};

// Renders every selected frame first (a failing case leaves every reference as it was), then
// writes each reference atomically (write_exr), half unless a value exceeds half's range.
struct GoldenUpdateCallbacks {
    std::function<void(const GoldenCase&, int frame, double seconds)> rendered;
    std::function<void(const GoldenReferenceWrite&)> written;
};
std::vector<GoldenReferenceWrite> update_goldens(const GoldenManifest& m, const GoldenOptions& options,
                                                 const GoldenUpdateCallbacks& callbacks = {});

struct GoldenMeasureOptions : GoldenOptions {
    std::array<uint32_t, 2> seeds{1, 2};  // the two seeds compared (must differ)
    double margin = 2.0;                  // threshold = margin x the largest noise (>= 1)
    double min_fail_percent = 0.5;        // floor for fail_percent
    bool dry_run = false;                 // measure, but leave the manifest as it is
};

// What measure_golden_noise found for one case.
struct GoldenMeasured {
    const GoldenCase* c = nullptr;
    GoldenNoise noise;          // one value (and outlier share) per frame of the case
    double threshold = 0.0;     // round_up(margin x the largest noise), 2 significant figures
    double fail_percent = 0.0;  // for cases that count outliers: max(margin x largest share, floor), <= 100
};

// Renders every selected case with the two seeds, compares them with the check's own code and
// writes the thresholds and the noise into the manifest (atomically; the new manifest is parsed
// as check parses it first, so measure never writes one check rejects). Cases without
// pixel_threshold keep outliers unchecked. on_case is called as each case is measured.
std::vector<GoldenMeasured> measure_golden_noise(const GoldenManifest& m, const GoldenMeasureOptions& options,
                                                 const std::function<void(const GoldenMeasured&)>& on_case = {});

}  // namespace orbitrace
