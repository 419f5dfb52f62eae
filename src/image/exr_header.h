// Internal to src/image (include image/image_io.h from outside the stage): what goes into the
// header of the EXRs writeFrame writes besides the pixels: each channel's type and the standard
// attributes of a FrameInfo.
#pragma once

#include "image/image_io.h"

#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfRational.h>

#include <string>

namespace hf::image::detail {

// True for the channels stored as half: R, G, B, A and the layers "N." and "albedo." (film's
// convention: colour, normals and albedo need no more than half's 11 bits). Depth, position and
// everything else (ids, Cryptomatte) stay 32-bit float.
bool isHalfChannel(const std::string& name);

// The Rational OpenEXR's framesPerSecond holds for `fps` (FrameInfo::framesPerSecond says which).
Imf::Rational framesPerSecondRational(double fps);

// "YYYY:MM:DD hh:mm:ss" of `secondsSinceEpoch` in UTC (OpenEXR's capDate format).
std::string capDateUtc(long long secondsSinceEpoch);

// Adds the attributes of `info` (and the ones always written: chromaticities, the screen window)
// to `header`, the extras last and never over an attribute already there.
void addFrameAttributes(Imf::Header& header, const FrameInfo& info);

}  // namespace hf::image::detail
