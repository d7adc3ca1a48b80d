// PNG headers are checked before decoding: a huge declared size, the wrong bit depth, colour
// type or size are refused with the file's path, without allocating the image.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "voxmocap/io/png_io.h"

namespace voxmocap {
namespace {

std::string TempPath(const std::string& name) { return ::testing::TempDir() + "/" + name; }

uint32_t Crc32(const std::string& bytes) {
  uint32_t c = 0xFFFFFFFFu;
  for (const unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

std::string Be32(uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8), static_cast<char>(v)};
}

std::string Chunk(const std::string& type, const std::string& data) {
  return Be32(static_cast<uint32_t>(data.size())) + type + data + Be32(Crc32(type + data));
}

// A well-formed header (valid CRC) declaring width x height, then a tiny image stream:
// what a hostile file looks like (the real one compresses the zeros to ~1/1000).
std::string WriteDeclaredPng(const std::string& name, uint32_t width, uint32_t height, int depth, int colour) {
  std::string ihdr = Be32(width) + Be32(height);
  ihdr += {static_cast<char>(depth), static_cast<char>(colour), 0, 0, 0};
  // zlib stream of a few zero bytes.
  const std::string idat("\x78\x9c\x63\x00\x00\x00\x01\x00\x01", 9);
  const std::string path = TempPath(name);
  std::ofstream(path, std::ios::binary) << std::string("\x89PNG\r\n\x1a\n", 8) << Chunk("IHDR", ihdr)
                                        << Chunk("IDAT", idat) << Chunk("IEND", "");
  return path;
}

std::string ErrorOf(void (*read)(const std::string&, int, int), const std::string& path, int w = 0, int h = 0) {
  try {
    read(path, w, h);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
void Read16(const std::string& p, int w, int h) { ReadPng16(p, w, h); }
void Read8(const std::string& p, int w, int h) { ReadPng8(p, w, h); }

TEST(PngLimits, HugeDeclaredSizeIsRefusedBeforeDecoding) {
  const std::string path = WriteDeclaredPng("huge.png", 30000, 30000, 16, 0);
  const std::string e = ErrorOf(Read16, path);
  EXPECT_NE(e.find("declares 30000 x 30000"), std::string::npos) << e;
  EXPECT_NE(e.find(path), std::string::npos) << e;
  const std::string wide = WriteDeclaredPng("wide.png", 0x80000000u, 1, 8, 0);
  EXPECT_NE(ErrorOf(Read8, wide).find("beyond the limit"), std::string::npos);
  const std::string zero = WriteDeclaredPng("zero.png", 0, 10, 8, 0);
  EXPECT_NE(ErrorOf(Read8, zero).find("declares 0 x 10"), std::string::npos);
}

TEST(PngLimits, WrongDepthColourOrSizeNamesTheFile) {
  const std::string rgb = WriteDeclaredPng("rgb.png", 4, 4, 8, 2);
  EXPECT_NE(ErrorOf(Read8, rgb).find("colour type 2"), std::string::npos) << ErrorOf(Read8, rgb);
  const std::string palette = WriteDeclaredPng("palette.png", 4, 4, 8, 3);
  EXPECT_NE(ErrorOf(Read8, palette).find("not a single-channel"), std::string::npos);
  std::vector<uint8_t> labels(32 * 24, 3);
  const std::string path = TempPath("labels24.png");
  WritePng8(path, labels.data(), 32, 24);
  EXPECT_NE(ErrorOf(Read16, path).find("8 bits a pixel, expected a 16-bit depth image"), std::string::npos)
      << ErrorOf(Read16, path);
  const std::string e = ErrorOf(Read8, path, 640, 480);
  EXPECT_NE(e.find("is 32 x 24, expected 640 x 480"), std::string::npos) << e;
  EXPECT_NE(e.find(path), std::string::npos);
  EXPECT_EQ(ReadPng8(path, 32, 24).pixels, labels);
  EXPECT_THROW(ReadPng8(path, 32, 0), std::invalid_argument);
  // Cut inside the header.
  const std::string cut = TempPath("cut_header.png");
  std::ofstream(cut, std::ios::binary) << std::string("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  EXPECT_NE(ErrorOf(Read8, cut).find("no image header"), std::string::npos);
}

}  // namespace
}  // namespace voxmocap
