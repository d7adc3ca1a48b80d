// Whole-file reads with a size limit and writes that never leave a partial file.
#pragma once

#include <cstddef>
#include <string>

namespace voxmocap {

// The bytes of `path`. std::runtime_error naming the file for a missing or unreadable file
// or a directory; std::invalid_argument for a file larger than max_bytes (checked before
// anything is read). `what` starts the message ("rig", "load forest").
std::string ReadFileLimited(const std::string& path, size_t max_bytes, const std::string& what);

// Writes `size` bytes to a temporary file beside `path`, then renames it over `path`: a
// reader sees the old file or the whole new one, never a part (a crash, a full disk, a
// SIGTERM). std::runtime_error naming the file on failure; the temporary file is removed.
void WriteFileAtomically(const std::string& path, const void* data, size_t size, const std::string& what);

}  // namespace voxmocap
