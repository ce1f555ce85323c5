#pragma once

// PNG input and output of depth, colour and label images, and colour maps for looking at them.
// (Issue 3, ready for the simulator.) OpenCV is used only in image_io.cc.
//
// Every reader names the file and what it found when the image is not what it must be; every
// writer encodes in memory and writes atomically (temporary file + rename).

#include <cstdint>
#include <string>

#include "mocap/core/image.h"
#include "mocap/core/status.h"
#include "mocap/io/atomic_output.h"

namespace mocap {

// Depth: a 16-bit single-channel PNG (uint16 millimetres, 0 = no measurement). Anything else (an
// 8-bit or a colour PNG, a JPEG) is an error such as "d.png: expected a 16-bit single-channel PNG,
// found 8-bit 3-channel". `depth` is resized in place, so a reused buffer does not reallocate.
Status ReadDepthPng(const std::string& path, DepthImage* depth);
Status WriteDepthPng(const std::string& path, const DepthImage& depth);

// Colour: an 8-bit PNG or a JPEG with 1 (grey), 3 or 4 (alpha dropped) channels, returned as RGB.
Status ReadColorImage(const std::string& path, ColorImage* color);
Status WriteColorPng(const std::string& path, const ColorImage& color);

// Labels (e.g. body-part maps): an 8-bit single-channel PNG of the raw label values.
Status ReadLabelPng(const std::string& path, LabelImage* labels);
Status WriteLabelPng(const std::string& path, const LabelImage& labels);

// Reads only the PNG header: size, bit depth (8 or 16) and channel count. Cheap; used to check a
// sequence up front without decoding every frame.
struct PngInfo {
  int width = 0;
  int height = 0;
  int bit_depth = 0;
  int channels = 0;
};
Status ReadPngInfo(const std::string& path, PngInfo* info);

// Every PNG we write carries a tEXt chunk "Software: libmocap"; PngFileKind() accepts an existing
// file only when it has it (a picture of ours that a tool may replace: atomic_output.h).
constexpr const char* kPngMarkerText = "libmocap";
OutputKind PngFileKind();
// WriteColorPng of a standalone picture a tool writes: refuses to replace a file that is not a
// picture of ours (CheckOutput with PngFileKind).
Status ReplaceColorPng(const std::string& path, const ColorImage& color);

// A turbo-like colour map of depth: near_mm is dark blue, far_mm dark red, values outside are
// clamped, 0 (no measurement) is black.
void ColorizeDepth(const DepthImage& depth, uint16_t near_mm, uint16_t far_mm, ColorImage* color);

// 16 well-separated colours for labels 0..15 (body parts); 255 (background) is black, any other
// label white.
Rgb8 PartColor(int label);
void ColorizeLabels(const LabelImage& labels, ColorImage* color);

}  // namespace mocap
