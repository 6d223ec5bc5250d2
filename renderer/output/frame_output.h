// A rendered frame as an OpenEXR image: RGBA, optional first-hit AOV layers, and header
// attributes describing the camera (OpenEXR's standard worldToCamera / worldToNDC) and the render.
#pragma once

#include "camera/camera.h"
#include "denoise/denoise.h"
#include "imageio/exr.h"
#include "integrator/render.h"

#include <string>
#include <vector>

namespace orbitrace {

struct FrameInfo {
    int frame = 0;
    double fps = 24.0;
    int spp = 0;
    uint32_t seed = 0;
    int max_depth = 0;
    double shutter = 0.0;
    double render_seconds = 0.0;
    CameraPose pose;  // at the start of the shutter interval
    PinholeProjection projection;
    std::string scene_file;
    std::string capture_date;  // capDate ("YYYY:MM:DD HH:MM:SS", UTC); empty: not written
    // Further string attributes, written as "orbitrace:<key>" (the render's fingerprint).
    std::vector<std::pair<std::string, std::string>> string_attributes;
};

// OpenEXR camera space is left-handed: +X right, +Y up, +Z the viewing direction, so
// worldToCamera = diag(1, 1, -1) * camera_from_world (glTF's camera looks down -Z).
// Returned in glm's column-vector convention; write_exr stores the Imath (row-vector) form.
mat4 exr_world_to_camera(const CameraPose& pose);
// NDC: (0,0) top-left and (1,1) bottom-right of the display window, after the homogeneous divide.
mat4 exr_world_to_ndc(const CameraPose& pose, const PinholeProjection& projection);

// A frame rate as OpenEXR's framesPerSecond: 24 -> 24/1, 23.976023976... -> 24000/1001.
ExrRational exr_rational(double fps);
// Now, in OpenEXR's capDate format, UTC.
std::string utc_capture_date();

// AOV names accepted by --aov.
const std::vector<std::string>& known_aovs();

ExrImage make_frame_exr(const RenderOutput& out, const FrameInfo& info, const std::vector<std::string>& aovs);

// The frame denoised (`orbitrace denoise`): it needs the layers albedo, normal, position, the
// half-buffers half0 / half1 and emitted (`--aov albedo,normal,position,halves`); main R, G, B become the
// denoised radiance, the raw beauty is added as `noisy` (replacing one that is there: a frame is
// always denoised from its raw beauty), everything else is kept. Throws InputError naming `file`
// and the missing layer.
//
// With `neighbours` (other frames of the sequence, e.g. f-R ... f+R, each with the same layers and
// OpenEXR's worldToNDC), each pixel's half-buffers first average in what the neighbours saw at the
// same world point: its position projected through a neighbour's worldToNDC and read bilinearly
// from the four pixels around it there, each kept only where it has the same position (within 1 %
// of the distance to the camera) and normal (cos > 0.9), so disocclusions are rejected, and where
// the two frames' guides (temporal_guide) agree within DenoiseSettings::temporal_tolerance, so a
// highlight that moved with the camera is not averaged in; at least half the bilinear weight must
// remain. A neighbour d frames away weighs exp(-d^2 / (2 R^2)), R the farthest one's. Each half
// with the same half of the neighbours, so what is averaged stays independent for the denoiser
// (which taps are kept depends on guides and a noise estimate that see both halves). `guides`,
// if given, holds temporal_guide of the frame and of each neighbour (in order), computed once per
// frame by whoever denoises a sequence; otherwise they are made here (std::invalid_argument if
// they do not match).
struct TemporalGuides {
    const std::vector<vec3>* own = nullptr;
    std::vector<const std::vector<vec3>*> neighbours;
};
ExrImage denoise_frame_exr(const ExrImage& frame, const std::string& file, const DenoiseSettings& settings = {},
                           const std::vector<const ExrImage*>& neighbours = {}, const TemporalGuides* guides = nullptr);

// A frame's guide for --temporal: its spatially denoised radiance (R, G, B of denoise_frame_exr
// without neighbours).
std::vector<vec3> temporal_guide(const ExrImage& frame, const std::string& file, const DenoiseSettings& settings = {});

}  // namespace orbitrace
