// Internal to src/image (include image/image_io.h from outside the stage): what goes into the
// header of the EXRs writeFrame writes besides the pixels: each channel's type and the standard
// attributes of a FrameInfo.
#pragma once

#include "image/image_io.h"

#include <OpenEXR/ImfHeader.h>
#include <Imath/half.h>
#include <OpenEXR/ImfRational.h>

#include <cstddef>
#include <span>
#include <string>

namespace hf::image::detail {

// True for the channels stored as half: R, G, B, A and the layers "N." and "albedo." (film's
// convention: colour, normals and albedo need no more than half's 11 bits). Depth, position and
// everything else (ids, Cryptomatte) stay 32-bit float.
bool isHalfChannel(const std::string& name);

// `value` as a half that is never inf or NaN: beyond +-65504 (half's largest) clamped, NaN as 0. A
// compositor multiplies and divides by A; one inf or NaN there spreads through a whole comp.
Imath::half finiteHalf(float value);

// finiteHalf of the values at `halfChannels` of pixels [first, last) of `pixels` (interleaved,
// `channels` floats per pixel) into `out` (interleaved, halfChannels.size() per pixel, from pixel
// `first` on). With the CPU's F16C instructions where it has them: the same bits as Imath's
// conversion (round to nearest even; MXCSR's flush-to-zero and denormals-are-zero cannot change a
// result, since a float small enough for them is below half's smallest denormal), a tenth of the time.
void toFiniteHalves(const float* pixels, std::size_t channels, std::span<const std::size_t> halfChannels, std::size_t first, std::size_t last,
                    Imath::half* out);

// The Rational OpenEXR's framesPerSecond holds for `fps` (FrameInfo::framesPerSecond says which).
Imf::Rational framesPerSecondRational(double fps);

// "YYYY:MM:DD hh:mm:ss" of `secondsSinceEpoch` in UTC (OpenEXR's capDate format).
std::string capDateUtc(long long secondsSinceEpoch);

// Adds the attributes of `info` (and the ones always written: chromaticities, the screen window)
// to `header`, the extras last and never over an attribute already there.
void addFrameAttributes(Imf::Header& header, const FrameInfo& info);

}  // namespace hf::image::detail
