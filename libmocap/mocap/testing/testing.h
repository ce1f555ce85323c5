#pragma once

#include <string>

namespace mocap {
namespace testing {

// Path of ../shared/data relative to the source tree, or "" when it is absent. Tests that need
// the shared data call GTEST_SKIP() when this is empty, so a fresh clone still passes.
std::string SharedDataDir();

// A fresh, empty temporary directory for one test (removed at exit by the OS's tmp cleaning).
std::string MakeTempDir(const std::string& prefix);

// Absolute path of the project's build directory and of its source directory.
std::string BinaryDir();
std::string SourceDir();

}  // namespace testing
}  // namespace mocap
