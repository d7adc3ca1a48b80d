// Lossless PNG images of the dataset folder: 16-bit depth (mm) and 8-bit labels.
// Reading refuses what is not what the caller expects (a missing file, a truncated or
// corrupt PNG, the wrong bit depth, channel count or size) with the path in the message;
// the header is checked before anything is decoded, so no file allocates more than its
// declared size allows (kMaxPngSide a side).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace voxmocap {

template <typename T>
struct Image {
  int width = 0, height = 0;
  std::vector<T> pixels;  // row-major
};

// compression: zlib level 0-9 (1 is several times faster than the default, for a slightly larger file).
void WritePng16(const std::string& path, const uint16_t* pixels, int width, int height, int compression = 1);
void WritePng8(const std::string& path, const uint8_t* pixels, int width, int height, int compression = 1);
// The largest side read: the largest sensor image (Intrinsics::Validate).
constexpr int kMaxPngSide = 16384;

// expected_width/height: the size the caller needs (0, 0: any size up to kMaxPngSide).
Image<uint16_t> ReadPng16(const std::string& path, int expected_width = 0, int expected_height = 0);
Image<uint8_t> ReadPng8(const std::string& path, int expected_width = 0, int expected_height = 0);

}  // namespace voxmocap
