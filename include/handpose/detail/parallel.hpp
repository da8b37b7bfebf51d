// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace handpose::detail {

/// Number of workers for a num_threads parameter: 0 = all hardware threads, n = at most n.
[[nodiscard]] inline std::size_t worker_count(int num_threads) {
  if (num_threads > 0)
    return static_cast<std::size_t>(num_threads);
  return std::max(1u, std::thread::hardware_concurrency());
}

/// Calls fn(first, last, block) for the fixed-size blocks of [0, n). Blocks never depend on
/// num_threads, so a caller that writes one partial result per block and reduces them in
/// block order gets the same bits with 1 thread or 16. Workers take the next block as they
/// finish one (blocks of uneven cost, such as ICP restarts that converge early, keep every
/// worker busy). fn must not throw (an exception that leaves a std::jthread terminates the
/// program). Threads are created per call and joined before it returns; with one worker
/// nothing is spawned.
template <class Fn>
void for_each_block(std::size_t n, std::size_t block_size, int num_threads, const Fn& fn) {
  if (n == 0)
    return;
  const std::size_t blocks = (n + block_size - 1) / block_size;
  const std::size_t workers = std::min(worker_count(num_threads), blocks);
  if (workers <= 1) {
    for (std::size_t b = 0; b < blocks; ++b)
      fn(b * block_size, std::min(n, (b + 1) * block_size), b);
    return;
  }
  std::atomic<std::size_t> next{0};
  const auto run = [&] {
    for (std::size_t b; (b = next.fetch_add(1, std::memory_order_relaxed)) < blocks;)
      fn(b * block_size, std::min(n, (b + 1) * block_size), b);
  };
  std::vector<std::jthread> pool;
  pool.reserve(workers - 1);
  for (std::size_t w = 1; w < workers; ++w)
    pool.emplace_back(run);
  run();
}  // std::jthread joins on destruction

}  // namespace handpose::detail
