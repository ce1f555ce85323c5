#pragma once

// Limits shared by the options of several modules.

namespace mocap {

// The most worker threads any option accepts (mocap-track's --threads range): far more than a
// machine has, far fewer than would exhaust it (issue 15: --threads 100000 crashed TBB).
constexpr int kMaxThreads = 256;

}  // namespace mocap
