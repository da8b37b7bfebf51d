// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace handpose::detail {

/// Number of workers for a num_threads parameter: 0 = all hardware threads, n = at most n and
/// at most the hardware threads (more would only take turns on the same cores; the results do
/// not depend on the count).
[[nodiscard]] inline std::size_t worker_count(int num_threads) {
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  if (num_threads > 0)
    return std::min(static_cast<std::size_t>(num_threads), cores);
  return cores;
}

/// Workers kept for a run of many short parallel loops (an ICP's passes: spawning threads for
/// each pass of a few thousand points costs more than the pass), with the fixed blocks and
/// results of for_each_block() below, which makes a team for one loop; the helpers sleep between
/// loops and the calling thread works too, so a helper that wakes late only leaves it more blocks.
/// One loop at a time, from the thread that made the team.
class ThreadTeam {
 public:
  /// Up to `workers` workers: the calling thread and helpers. A helper the system cannot make
  /// (std::system_error) is done without: the blocks, hence the results, do not depend on
  /// how many workers there are.
  explicit ThreadTeam(std::size_t workers) {
    try {
      helpers_.reserve(workers > 1 ? workers - 1 : 0);
      for (std::size_t w = 1; w < workers; ++w)
        helpers_.emplace_back([this] { serve(); });
    } catch (const std::system_error&) {
      // Fewer helpers; the ones made serve as usual.
    }
  }
  ~ThreadTeam() { stop(); }  // the helpers join here (std::jthread)
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  [[nodiscard]] std::size_t workers() const noexcept { return helpers_.size() + 1; }

  /// fn(first, last, block) for the fixed-size blocks of [0, n); fn must not throw.
  template <class Fn>
  void for_each_block(std::size_t n, std::size_t block_size, const Fn& fn) {
    const std::size_t blocks = n == 0 ? 0 : (n + block_size - 1) / block_size;
    if (helpers_.empty() || blocks <= 1) {
      for (std::size_t b = 0; b < blocks; ++b)
        fn(b * block_size, std::min(n, (b + 1) * block_size), b);
      return;
    }
    const auto call = [](const void* f, std::size_t first, std::size_t last, std::size_t b) {
      (*static_cast<const Fn*>(f))(first, last, b);
    };
    {
      const std::lock_guard lock(mutex_);
      job_ = Job{call, &fn, n, block_size, blocks};
      next_.store(0, std::memory_order_relaxed);
      busy_ = helpers_.size();
      ++generation_;
    }
    start_.notify_all();
    work();
    std::unique_lock lock(mutex_);
    done_.wait(lock, [&] { return busy_ == 0; });
  }

 private:
  struct Job {
    void (*call)(const void*, std::size_t, std::size_t, std::size_t) = nullptr;
    const void* fn = nullptr;
    std::size_t n = 0, block_size = 1, blocks = 0;
  };
  void stop() {
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
    }
    start_.notify_all();
  }
  void work() {
    for (std::size_t b; (b = next_.fetch_add(1, std::memory_order_relaxed)) < job_.blocks;)
      job_.call(job_.fn, b * job_.block_size, std::min(job_.n, (b + 1) * job_.block_size), b);
  }
  void serve() {
    std::uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock lock(mutex_);
        start_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_)
          return;
        seen = generation_;
      }
      work();
      bool last = false;
      {
        const std::lock_guard lock(mutex_);
        last = --busy_ == 0;
      }
      if (last)
        done_.notify_one();
    }
  }
  std::mutex mutex_;
  std::condition_variable start_, done_;
  Job job_;
  std::atomic<std::size_t> next_{0};
  std::size_t busy_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  std::vector<std::jthread> helpers_;  // last: joined before the members they use go
};

/// Calls fn(first, last, block) for the fixed-size blocks of [0, n). Blocks never depend on
/// num_threads, so a caller that writes one partial result per block and reduces them in
/// block order gets the same bits with 1 thread or 16. Workers take the next block as they
/// finish one (blocks of uneven cost, such as ICP restarts that converge early, keep every
/// worker busy). fn must not throw (an exception that leaves a std::jthread terminates the
/// program). A team of threads is made for the call and joined before it returns; with one
/// worker nothing is spawned.
template <class Fn>
void for_each_block(std::size_t n, std::size_t block_size, int num_threads, const Fn& fn) {
  const std::size_t blocks = n == 0 ? 0 : (n + block_size - 1) / block_size;
  ThreadTeam team(std::min(worker_count(num_threads), blocks));
  team.for_each_block(n, block_size, fn);
}

}  // namespace handpose::detail
