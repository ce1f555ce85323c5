#pragma once

// Independent tasks on a TBB pool of a given size (the tools' --threads), kept out of the headers
// that use it.

#include <functional>

namespace mocap {

// Calls work(0) ... work(count - 1), on up to `threads` threads (1: in order on this thread). The
// tasks must be independent: each writes only its own outputs, so the results do not depend on the
// number of threads.
void ParallelForEach(int count, int threads, const std::function<void(int)>& work);

// Calls work(begin, end) on ranges that together cover [0, count) once, on up to `threads`
// threads (1: work(0, count) on this thread). The same pool as ParallelForEach: the library's
// parallel work shares one TBB arena per thread count, so that the machine's worker threads are
// where the next piece of work is instead of idling in another arena.
void ParallelForRanges(int count, int threads, const std::function<void(int, int)>& work);

}  // namespace mocap
