#include "mocap/core/parallel.h"

#include <atomic>
#include <vector>

#include <gtest/gtest.h>

namespace mocap {
namespace {

TEST(ParallelForEach, RunsEveryTaskOnceWhateverTheThreadCount) {
  for (int threads : {1, 2, 4}) {
    std::vector<int> calls(100, 0);
    std::atomic<int> total{0};
    ParallelForEach(100, threads, [&](int i) {
      ++calls[i];
      total += i;
    });
    EXPECT_EQ(calls, std::vector<int>(100, 1)) << threads << " threads";
    EXPECT_EQ(total.load(), 99 * 100 / 2);
  }
  int runs = 0;
  ParallelForEach(0, 2, [&](int) { ++runs; });
  EXPECT_EQ(runs, 0);
}

}  // namespace
}  // namespace mocap
