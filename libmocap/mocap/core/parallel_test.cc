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

TEST(ParallelForRanges, CoversEveryIndexOnceWhateverTheThreadCount) {
  for (int threads : {1, 2, 4}) {
    for (int count : {1, 7, 1000}) {
      std::vector<std::atomic<int>> calls(count);
      std::atomic<int> ranges{0};
      ParallelForRanges(count, threads, [&](int begin, int end) {
        ASSERT_LE(0, begin);
        ASSERT_LT(begin, end);
        ASSERT_LE(end, count);
        ++ranges;
        for (int i = begin; i < end; ++i) ++calls[i];
      });
      for (int i = 0; i < count; ++i) ASSERT_EQ(calls[i].load(), 1) << i;
      // One thread: the whole range at once, on this thread.
      if (threads == 1) {
        EXPECT_EQ(ranges.load(), 1);
      }
    }
  }
  int runs = 0;
  ParallelForRanges(0, 2, [&](int, int) { ++runs; });
  EXPECT_EQ(runs, 0);
}

}  // namespace
}  // namespace mocap
