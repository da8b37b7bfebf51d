// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <vector>

#include <handpose/detail/parallel.hpp>
#include <support/catch.hpp>

using handpose::detail::for_each_block;
using handpose::detail::ThreadTeam;

namespace {

// Each block's range, recorded by block: every block once, with the range that fixed-size
// blocks of [0, n) give.
struct Visits {
  std::vector<std::size_t> first, last, count;
  explicit Visits(std::size_t blocks) : first(blocks), last(blocks), count(blocks) {}
  void operator()(std::size_t f, std::size_t l, std::size_t b) {
    first[b] = f;
    last[b] = l;
    ++count[b];
  }
  [[nodiscard]] bool exact(std::size_t n, std::size_t block) const {
    for (std::size_t b = 0; b < count.size(); ++b) {
      if (count[b] != 1 || first[b] != b * block || last[b] != std::min(n, (b + 1) * block))
        return false;
    }
    return true;
  }
};

}  // namespace

TEST_CASE("for_each_block and ThreadTeam visit every fixed block once", "[core][threads]") {
  for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{511}, std::size_t{512},
                              std::size_t{513}, std::size_t{5000}}) {
    const std::size_t blocks = (n + 511) / 512;
    for (const int threads : {1, 2, 3, 0}) {
      Visits v(blocks);
      for_each_block(n, 512, threads,
                     [&](std::size_t f, std::size_t l, std::size_t b) { v(f, l, b); });
      CHECK(v.exact(n, 512));
    }
    for (const std::size_t workers : {std::size_t{1}, std::size_t{2}, std::size_t{4}}) {
      ThreadTeam team(workers);
      CHECK(team.workers() == workers);
      Visits v(blocks);
      team.for_each_block(n, 512, [&](std::size_t f, std::size_t l, std::size_t b) { v(f, l, b); });
      CHECK(v.exact(n, 512));
    }
  }
}

TEST_CASE("a ThreadTeam runs many loops in a row, each on the last one's writes",
          "[core][threads]") {
  // An ICP run is 30 or more loops on one team: each loop must see the last one's writes and
  // finish all its blocks before the next starts. Every loop adds one to each value it finds,
  // so a block run twice, skipped, or run before the last loop's write to it shows in the sums.
  ThreadTeam team(3);
  std::vector<double> values(4000, 0.0);
  std::vector<double> partial(8);
  for (int loop = 1; loop <= 500; ++loop) {
    team.for_each_block(values.size(), 512, [&](std::size_t f, std::size_t l, std::size_t b) {
      double s = 0.0;
      for (std::size_t i = f; i < l; ++i) {
        values[i] += 1.0;
        s += values[i];
      }
      partial[b] = s;
    });
    for (std::size_t b = 0; b < partial.size(); ++b) {
      const double len = static_cast<double>(std::min<std::size_t>(512, 4000 - b * 512));
      REQUIRE(partial[b] == len * loop);  // integers: exact in double
    }
  }
  CHECK(std::all_of(values.begin(), values.end(), [](double v) { return v == 500.0; }));
  std::atomic<int> calls{0};
  team.for_each_block(0, 512, [&](std::size_t, std::size_t, std::size_t) { ++calls; });
  CHECK(calls == 0);
}
