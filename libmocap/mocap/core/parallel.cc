#include "mocap/core/parallel.h"

#include <map>
#include <memory>
#include <mutex>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace mocap {
namespace {

// One arena per thread count, kept for the process (creating one per call would re-bind workers).
tbb::task_arena* ArenaFor(int threads) {
  static std::mutex mutex;
  static std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
  std::lock_guard<std::mutex> lock(mutex);
  std::unique_ptr<tbb::task_arena>& arena = arenas[threads];
  if (!arena) arena = std::make_unique<tbb::task_arena>(threads);
  return arena.get();
}

}  // namespace

void ParallelForEach(int count, int threads, const std::function<void(int)>& work) {
  if (threads <= 1 || count <= 1) {
    for (int i = 0; i < count; ++i) work(i);
    return;
  }
  ArenaFor(threads)->execute([&] { tbb::parallel_for(0, count, [&](int i) { work(i); }); });
}

void ParallelForRanges(int count, int threads, const std::function<void(int, int)>& work) {
  if (count <= 0) return;
  if (threads <= 1 || count <= 1) {
    work(0, count);
    return;
  }
  ArenaFor(threads)->execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, count),
                      [&](const tbb::blocked_range<int>& r) { work(r.begin(), r.end()); });
  });
}

}  // namespace mocap
