#include "voxmocap/core/file_util.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "voxmocap/core/check.h"

namespace voxmocap {

std::string ReadFileLimited(const std::string& path, size_t max_bytes, const std::string& what) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  VOXMOCAP_CHECK_IO(!ec && std::filesystem::exists(status), what << ": cannot open '" << path << "' (no such file)");
  VOXMOCAP_CHECK_IO(!std::filesystem::is_directory(status), what << ": '" << path << "' is a directory, not a file");
  const auto size = std::filesystem::file_size(path, ec);
  VOXMOCAP_CHECK(ec || size <= max_bytes,
                 what << ": '" << path << "' is " << size << " bytes, more than the limit of " << max_bytes);
  std::ifstream in(path, std::ios::binary);
  VOXMOCAP_CHECK_IO(in.good(), what << ": cannot open '" << path << "'");
  std::string bytes;
  // A special file (a pipe) has no size: read it, but never past the limit.
  char buffer[1 << 16];
  while (in) {
    in.read(buffer, sizeof(buffer));
    bytes.append(buffer, static_cast<size_t>(in.gcount()));
    VOXMOCAP_CHECK(bytes.size() <= max_bytes, what << ": '" << path << "' is more than the limit of " << max_bytes
                                                   << " bytes");
  }
  VOXMOCAP_CHECK_IO(!in.bad(), what << ": reading '" << path << "' failed");
  return bytes;
}

void WriteFileAtomically(const std::string& path, const void* data, size_t size, const std::string& what) {
  // Beside the target, so that the rename stays on one file system.
  const std::string tmp = path + ".tmp-" + std::to_string(getpid());
  FILE* f = std::fopen(tmp.c_str(), "wb");
  VOXMOCAP_CHECK_IO(f != nullptr, what << ": cannot write '" << path << "': " << std::strerror(errno));
  const bool written = size == 0 || std::fwrite(data, 1, size, f) == size;
  const int saved_errno = errno;
  const bool flushed = std::fflush(f) == 0 && fsync(fileno(f)) == 0;
  const bool closed = std::fclose(f) == 0;
  if (!(written && flushed && closed)) {
    std::remove(tmp.c_str());
    VOXMOCAP_CHECK_IO(false, what << ": writing '" << path << "' failed: " << std::strerror(written ? errno : saved_errno));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    VOXMOCAP_CHECK_IO(false, what << ": cannot write '" << path << "': " << std::strerror(e));
  }
}

}  // namespace voxmocap
