#include "voxmocap/io/png_io.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "voxmocap/core/check.h"
#include "voxmocap/core/file_util.h"

namespace voxmocap {

namespace {

template <typename T>
void WritePng(const std::string& path, const T* pixels, int width, int height, int compression, int type) {
  VOXMOCAP_CHECK(pixels && width > 0 && height > 0, "png: empty image for '" << path << "'");
  VOXMOCAP_CHECK(compression >= 0 && compression <= 9, "png: compression must be 0..9, got " << compression);
  const cv::Mat m(height, width, type, const_cast<T*>(pixels));
  std::vector<uint8_t> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(".png", m, bytes, {cv::IMWRITE_PNG_COMPRESSION, compression});
  } catch (const cv::Exception& e) {
    VOXMOCAP_CHECK_IO(false, "png: cannot write '" << path << "': " << e.what());
  }
  VOXMOCAP_CHECK_IO(ok, "png: cannot encode '" << path << "'");
  // Whole or not at all: a recording cut off leaves no truncated frame behind.
  WriteFileAtomically(path, bytes.data(), bytes.size(), "png");
}

uint32_t BigEndian32(const unsigned char* b) {
  return uint32_t{b[0]} << 24 | uint32_t{b[1]} << 16 | uint32_t{b[2]} << 8 | uint32_t{b[3]};
}

// Checks the IHDR chunk before anything is decoded: a file of a few kilobytes can declare
// 30000 x 30000 pixels, which the decoder would allocate and inflate in full.
void CheckPngHeader(const std::string& path, int bit_depth, const char* what, int expected_width,
                    int expected_height) {
  std::ifstream probe(path, std::ios::binary);
  VOXMOCAP_CHECK_IO(probe.good(), "png: cannot open '" << path << "'");
  unsigned char h[33] = {};
  probe.read(reinterpret_cast<char*>(h), sizeof(h));
  VOXMOCAP_CHECK(probe.gcount() >= 8 && std::memcmp(h, "\x89PNG\r\n\x1a\n", 8) == 0,
                 "png: '" << path << "' is not a PNG file");
  VOXMOCAP_CHECK(probe.gcount() == 33 && BigEndian32(h + 8) == 13 && std::memcmp(h + 12, "IHDR", 4) == 0,
                 "png: '" << path << "' is truncated or corrupt (no image header)");
  const uint32_t width = BigEndian32(h + 16), height = BigEndian32(h + 20);
  const int depth = h[24], colour = h[25];
  VOXMOCAP_CHECK(width >= 1 && height >= 1 && width <= kMaxPngSide && height <= kMaxPngSide,
                 "png: '" << path << "' declares " << width << " x " << height << " pixels, beyond the limit of "
                          << kMaxPngSide << " a side");
  // Colour type 0 is greyscale: one channel.
  VOXMOCAP_CHECK(colour == 0, "png: '" << path << "' is not a single-channel image (PNG colour type " << colour
                                       << "), expected a " << what << " image");
  VOXMOCAP_CHECK(depth == bit_depth, "png: '" << path << "' has " << depth << " bits a pixel, expected a " << what
                                              << " image");
  VOXMOCAP_CHECK((expected_width == 0 && expected_height == 0) ||
                     (static_cast<int64_t>(width) == expected_width && static_cast<int64_t>(height) == expected_height),
                 "png: '" << path << "' is " << width << " x " << height << ", expected " << expected_width << " x "
                          << expected_height);
}

template <typename T>
Image<T> ReadPng(const std::string& path, int depth, const char* what, int expected_width, int expected_height) {
  VOXMOCAP_CHECK(expected_width >= 0 && expected_height >= 0 && (expected_width == 0) == (expected_height == 0),
                 "png: expected size " << expected_width << " x " << expected_height << " for '" << path << "'");
  CheckPngHeader(path, depth == CV_16U ? 16 : 8, what, expected_width, expected_height);
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    VOXMOCAP_CHECK(false, "png: '" << path << "' is corrupt: " << e.what());
  }
  VOXMOCAP_CHECK(!m.empty(), "png: '" << path << "' is truncated or corrupt");
  VOXMOCAP_CHECK(m.channels() == 1, "png: '" << path << "' has " << m.channels() << " channels, expected a "
                                              << what << " image with 1");
  VOXMOCAP_CHECK(m.depth() == depth, "png: '" << path << "' is not a " << what << " image");
  VOXMOCAP_CHECK(m.isContinuous(), "png: '" << path << "' decoded to a non-contiguous image");
  Image<T> out;
  out.width = m.cols;
  out.height = m.rows;
  out.pixels.assign(m.ptr<T>(), m.ptr<T>() + static_cast<size_t>(m.cols) * m.rows);
  return out;
}

}  // namespace

void WritePng16(const std::string& path, const uint16_t* pixels, int width, int height, int compression) {
  WritePng(path, pixels, width, height, compression, CV_16UC1);
}
void WritePng8(const std::string& path, const uint8_t* pixels, int width, int height, int compression) {
  WritePng(path, pixels, width, height, compression, CV_8UC1);
}
Image<uint16_t> ReadPng16(const std::string& path, int expected_width, int expected_height) {
  return ReadPng<uint16_t>(path, CV_16U, "16-bit depth", expected_width, expected_height);
}
Image<uint8_t> ReadPng8(const std::string& path, int expected_width, int expected_height) {
  return ReadPng<uint8_t>(path, CV_8U, "8-bit label", expected_width, expected_height);
}

}  // namespace voxmocap
