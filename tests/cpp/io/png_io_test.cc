#include "voxmocap/io/png_io.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>

namespace voxmocap {
namespace {

std::string TempPath(const std::string& name) { return ::testing::TempDir() + "/" + name; }

TEST(PngIo, SixteenBitRoundTripIsLossless) {
  std::mt19937 rng(1);
  std::vector<uint16_t> depth(64 * 48);
  for (auto& d : depth) d = static_cast<uint16_t>(rng());
  const std::string path = TempPath("depth.png");
  WritePng16(path, depth.data(), 64, 48);
  const auto back = ReadPng16(path);
  EXPECT_EQ(back.width, 64);
  EXPECT_EQ(back.height, 48);
  EXPECT_EQ(back.pixels, depth);
  EXPECT_THROW(ReadPng8(path), std::invalid_argument);  // a depth image is not a label image
}

TEST(PngIo, RefusesMissingTruncatedAndForeignFiles) {
  EXPECT_THROW(ReadPng16(TempPath("absent.png")), std::runtime_error);
  std::vector<uint8_t> labels(32 * 32, 7);
  const std::string path = TempPath("labels.png");
  WritePng8(path, labels.data(), 32, 32);
  EXPECT_EQ(ReadPng8(path).pixels, labels);
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string cut = TempPath("cut.png");
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  EXPECT_THROW(ReadPng8(cut), std::invalid_argument);
  const std::string text = TempPath("text.png");
  std::ofstream(text) << "not a png at all";
  EXPECT_THROW(ReadPng8(text), std::invalid_argument);
  EXPECT_THROW(WritePng8("/nonexistent-dir/x.png", labels.data(), 32, 32), std::runtime_error);
}

}  // namespace
}  // namespace voxmocap
