#pragma once

// Independent tasks on a TBB pool of a given size (the tools' --threads), kept out of the headers
// that use it.

#include <functional>

namespace mocap {

// Calls work(0) ... work(count - 1), on up to `threads` threads (1: in order on this thread). The
// tasks must be independent: each writes only its own outputs, so the results do not depend on the
// number of threads.
void ParallelForEach(int count, int threads, const std::function<void(int)>& work);

}  // namespace mocap
