// Whole-file reads are bounded and name the file; writes are atomic (old file or new, no
// part, no temporary left behind). Saving a model or a rig goes through them.
#include "voxmocap/core/file_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_scenes.h"
#include "voxmocap/core/rig.h"

namespace voxmocap {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(FileUtil, AtomicWriteReplacesWholeAndLeavesNoTemporary) {
  const fs::path d = FreshDir("atomic");
  const std::string path = (d / "a.json").string();
  WriteFileAtomically(path, "old", 3, "test");
  WriteFileAtomically(path, "new contents", 12, "test");
  EXPECT_EQ(Slurp(path), "new contents");
  // The target is a non-empty directory: the rename fails, the error names it, nothing is left.
  fs::create_directories(d / "blocked" / "inside");
  try {
    WriteFileAtomically((d / "blocked").string(), "x", 1, "test");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("blocked"), std::string::npos) << e.what();
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator{}), 2);
  EXPECT_THROW(WriteFileAtomically((d / "no" / "such" / "dir.json").string(), "x", 1, "test"), std::runtime_error);
}

TEST(FileUtil, LimitedReadNamesTheFile) {
  const fs::path d = FreshDir("limited");
  const std::string path = (d / "f.bin").string();
  WriteFileAtomically(path, "0123456789", 10, "test");
  EXPECT_EQ(ReadFileLimited(path, 10, "test"), "0123456789");
  try {
    ReadFileLimited(path, 9, "test");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("f.bin' is 10 bytes, more than the limit of 9"), std::string::npos)
        << e.what();
  }
  try {
    ReadFileLimited(d.string(), 100, "load forest");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadFileLimited((d / "absent").string(), 100, "test"), std::runtime_error);
}

TEST(FileUtil, RigSaveIsAtomicAndLoadRefusesADirectory) {
  const fs::path d = FreshDir("rigsave");
  const Rig rig = testing::RingRig(2);
  rig.Save((d / "rig.json").string());
  EXPECT_EQ(Rig::Load((d / "rig.json").string()).sensors.size(), 2u);
  EXPECT_THROW(Rig::Load(d.string()), std::runtime_error);
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator{}), 1);
}

}  // namespace
}  // namespace voxmocap
