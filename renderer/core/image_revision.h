// Which images this build renders: one number for every change that makes the same scene, camera
// and settings give other pixels (a default changed, a shading or loading fix, a new sampler).
// It is part of every frame's fingerprint (orbitrace:imageRevision), so `--resume` re-renders the
// frames an older build made instead of mixing the two builds' frames in one sequence. Changes
// that keep every pixel (speed, bit-identical refactors, new options off by default) leave it.
//
//   1  every build before the number existed (no orbitrace:imageRevision in the header)
//   2  the light tree became the default emitter sampler (--light-sampler tree), and every
//      image-changing fix up to then that the version number (0.1.0 throughout) did not mark
//   3  the albedo AOV is the first hit's directional albedo (specular, clearcoat and sheen
//      included), not its diffuse part: the AOV and every --denoise beauty change; and the
//      denoiser's features behind sharp first bounces (denoise=nfor8)
//
// The denoiser's own revision is in the fingerprint's settings (denoise=nforN) as well. What each
// step changed is also said in revision_changes_frames (sequence/fingerprint.cpp): a frame of an
// older revision that no step since touched (a beauty-only frame of revision 2) is kept on --resume.
// A new number needs its case there.
#pragma once

namespace orbitrace {

inline constexpr int kImageRevision = 3;

}  // namespace orbitrace
