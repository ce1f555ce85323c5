#pragma once

#include <string>

namespace mocap {
namespace testing {

// Path of ../shared/data relative to the source tree, or "" when it is absent. Tests that need
// the shared data call GTEST_SKIP() when this is empty, so a fresh clone still passes.
std::string SharedDataDir();

// A fresh, empty temporary directory for one test, removed with its contents when the test
// process exits normally (kept after a crash, or always with MOCAP_KEEP_TEST_DIRS=1).
std::string MakeTempDir(const std::string& prefix);

// Absolute path of the project's build directory and of its source directory.
std::string BinaryDir();
std::string SourceDir();

}  // namespace testing
}  // namespace mocap
