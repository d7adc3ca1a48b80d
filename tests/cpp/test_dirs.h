// Scratch folders for tests that write files: one a name and process (ctest runs each test
// in a process of its own), emptied when made and removed when the process exits, so that
// runs leave nothing behind in the temporary folder. VOXMOCAP_KEEP_TEST_DIRS=1 keeps them
// for a look after a failure.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace voxmocap::testing {

inline std::string FreshDir(const std::string& name) {
  struct Made {
    std::mutex mutex;
    std::vector<std::filesystem::path> paths;
    ~Made() {
      const char* keep = std::getenv("VOXMOCAP_KEEP_TEST_DIRS");
      if (keep != nullptr && std::string(keep) == "1") return;
      for (const auto& p : paths) {
        std::error_code ignored;
        std::filesystem::remove_all(p, ignored);
      }
    }
  };
  static Made made;
  const std::filesystem::path path =
      std::filesystem::path(::testing::TempDir()) / (name + "_" + std::to_string(::getpid()));
  std::error_code ignored;
  std::filesystem::remove_all(path, ignored);
  std::filesystem::create_directories(path);
  std::lock_guard<std::mutex> lock(made.mutex);
  made.paths.push_back(path);
  return path.string();
}

}  // namespace voxmocap::testing
