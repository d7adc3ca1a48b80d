// PNG depth and label loading (png_io.h): the bytes are written to a file (the loader reads
// paths) and read as 16-bit depth and as 8-bit labels, with and without a required size.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_common.h"
#include "voxmocap/io/png_io.h"

using namespace voxmocap;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir && *dir ? dir : "/tmp") + "/voxmocap-fuzz-png-" + std::to_string(getpid()) + ".png";
  }();
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  VOXMOCAP_FUZZ_BORDER({
    const Image<uint16_t> d = ReadPng16(path);
    if (d.pixels.size() != static_cast<size_t>(d.width) * d.height) __builtin_trap();
  });
  VOXMOCAP_FUZZ_BORDER({
    const Image<uint8_t> l = ReadPng8(path);
    if (l.pixels.size() != static_cast<size_t>(l.width) * l.height) __builtin_trap();
  });
  VOXMOCAP_FUZZ_BORDER({ ReadPng16(path, 64, 48); });
  return 0;
}
