// Runs independent tasks of uneven cost on the machine's cores: the
// completion's matching (ICP starts, sub-classes, lone entities) and the
// placing of its prototype meshes, the max-margin learner's separation
// oracles (one per training network). Each worker takes the next index when
// it is done with one, so a long task does not hold up a block of short
// ones. Results must not depend on which thread ran a task: callers write
// into per-index slots and combine them in index order afterwards.
#pragma once

#include <cstddef>
#include <functional>

namespace percept {

// Calls fn(i) once for every i in [0, n), on up to `threads` threads (0:
// one per core; the calling thread is one of them); returns when all calls
// have returned. fn must be safe to call concurrently for distinct i.
void ForEachIndex(size_t n, const std::function<void(size_t)>& fn, int threads = 0);

}  // namespace percept
