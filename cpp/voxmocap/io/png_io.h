// Lossless PNG images of the dataset folder: 16-bit depth (mm) and 8-bit labels.
// Reading refuses what is not what the caller expects (a missing file, a truncated or
// corrupt PNG, the wrong bit depth or channel count) with the path in the message.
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
Image<uint16_t> ReadPng16(const std::string& path);
Image<uint8_t> ReadPng8(const std::string& path);

}  // namespace voxmocap
