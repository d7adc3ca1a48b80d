#include "voxmocap/io/png_io.h"

#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "voxmocap/core/check.h"

namespace voxmocap {

namespace {

template <typename T>
void WritePng(const std::string& path, const T* pixels, int width, int height, int compression, int type) {
  VOXMOCAP_CHECK(pixels && width > 0 && height > 0, "png: empty image for '" << path << "'");
  VOXMOCAP_CHECK(compression >= 0 && compression <= 9, "png: compression must be 0..9, got " << compression);
  const cv::Mat m(height, width, type, const_cast<T*>(pixels));
  bool ok = false;
  try {
    ok = cv::imwrite(path, m, {cv::IMWRITE_PNG_COMPRESSION, compression});
  } catch (const cv::Exception& e) {
    VOXMOCAP_CHECK_IO(false, "png: cannot write '" << path << "': " << e.what());
  }
  VOXMOCAP_CHECK_IO(ok, "png: cannot write '" << path << "'");
}

template <typename T>
Image<T> ReadPng(const std::string& path, int depth, const char* what) {
  {
    std::ifstream probe(path, std::ios::binary);
    VOXMOCAP_CHECK_IO(probe.good(), "png: cannot open '" << path << "'");
    char magic[8] = {};
    probe.read(magic, 8);
    VOXMOCAP_CHECK(probe.gcount() == 8 && std::string(magic, 8) == "\x89PNG\r\n\x1a\n",
                   "png: '" << path << "' is not a PNG file");
  }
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
Image<uint16_t> ReadPng16(const std::string& path) { return ReadPng<uint16_t>(path, CV_16U, "16-bit depth"); }
Image<uint8_t> ReadPng8(const std::string& path) { return ReadPng<uint8_t>(path, CV_8U, "8-bit label"); }

}  // namespace voxmocap
