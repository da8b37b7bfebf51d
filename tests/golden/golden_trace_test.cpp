// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <span>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <support/catch.hpp>

#include "golden/golden_real.hpp"
#include "golden/golden_trace.hpp"

#ifndef HANDPOSE_GOLDEN_TRACE
#error "HANDPOSE_GOLDEN_TRACE must be defined by the build"
#endif
#ifndef HANDPOSE_GOLDEN_REAL
#error "HANDPOSE_GOLDEN_REAL must be defined by the build"
#endif

using namespace handpose;

namespace {

using RunKey = std::pair<std::string, std::uint64_t>;  // sequence, seed

// The recorded trace, its lines by run in frame order.
const std::map<RunKey, std::vector<std::string>>& recorded() {
  static const auto runs = [] {
    std::map<RunKey, std::vector<std::string>> out;
    std::ifstream in(HANDPOSE_GOLDEN_TRACE);
    for (std::string line; std::getline(in, line);) {
      std::istringstream ss(line);
      RunKey key;
      ss >> key.first >> key.second;
      out[key].push_back(line);
    }
    return out;
  }();
  return runs;
}

std::vector<std::string> tokens(const std::string& line) {
  std::istringstream ss(line);
  std::vector<std::string> out;
  for (std::string t; ss >> t;)
    out.push_back(t);
  return out;
}

// Equal words, and numbers within 1e-9 (poses, RMSE and score are in metres).
bool same_line(const std::string& got, const std::string& want) {
  const auto g = tokens(got), w = tokens(want);
  if (g.size() != w.size())
    return false;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (g[i] == w[i])
      continue;
    char* end_g = nullptr;
    char* end_w = nullptr;
    const double a = std::strtod(g[i].c_str(), &end_g);
    const double b = std::strtod(w[i].c_str(), &end_w);
    if (*end_g != '\0' || *end_w != '\0' || !(std::abs(a - b) <= 1e-9))
      return false;
  }
  return true;
}

// Every sequence at `seeds`, its first `frames` frames (0 = all), against the trace.
void check_against_trace(std::size_t frames, std::span<const std::uint64_t> seeds) {
  const auto all = synth::make_templates();
  REQUIRE(recorded().size() == synth::sequence_names().size() * std::size(test::golden_seeds));
  for (const auto& sequence : synth::sequence_names()) {
    for (const auto seed : seeds) {
      const auto& want = recorded().at({sequence, seed});
      std::size_t frame = 0;
      test::golden_trace(sequence, seed, frames, all, [&](const std::string& got) {
        REQUIRE(frame < want.size());
        INFO("recorded: " << want[frame]);
        INFO("now:      " << got);
        REQUIRE(same_line(got, want[frame]));
        ++frame;
      });
      REQUIRE(frame == (frames == 0 ? want.size() : std::min(frames, want.size())));
    }
  }
}

}  // namespace

TEST_CASE("golden trace: the line compare tells numbers 1e-9 apart from words", "[golden]") {
  const std::string a = "static 0 3 tracking 1 hand palm 1 0 0 0.25 inf 0.004";
  CHECK(same_line(a, a));
  CHECK(same_line(a, "static 0 3 tracking 1 hand palm 1 0 0 0.2500000000005 inf 0.004"));
  CHECK_FALSE(same_line(a, "static 0 3 tracking 1 hand palm 1 0 0 0.250000002 inf 0.004"));
  CHECK_FALSE(same_line(a, "static 0 3 tracking 1 hand fist 1 0 0 0.25 inf 0.004"));
  CHECK_FALSE(same_line(a, "static 0 3 searching 1 hand palm 1 0 0 0.25 inf 0.004"));
  CHECK_FALSE(same_line(a, "static 0 3 tracking 1 hand palm 1 0 0 0.25 0.004 inf"));
  CHECK_FALSE(same_line(a, a + " 1"));
}

TEST_CASE("golden trace: the first two frames of every sequence at seed 0 are as recorded",
          "[golden][matching]") {
  // A search and a confirming search, also under the sanitizers; every frame at every seed is
  // the [slow] case.
  check_against_trace(2, std::span(test::golden_seeds).first(1));
}

TEST_CASE("golden trace: every frame of every sequence at seeds 0-4 is as recorded",
          "[golden][matching][slow]") {
  check_against_trace(0, test::golden_seeds);
}

TEST_CASE("golden trace: the real frames (NYU, SR305, the ASL development set) are as recorded",
          "[golden][matching][real][slow]") {
  std::vector<std::string> want;
  std::ifstream in(HANDPOSE_GOLDEN_REAL);
  for (std::string line; std::getline(in, line);)
    want.push_back(line);
  REQUIRE(want.size() == 125);  // 1 NYU, 8 SR305 and 116 ASL frames
  std::size_t frame = 0;
  test::golden_real_trace(HANDPOSE_REAL_DATA_DIR, synth::make_templates(),
                          [&](const std::string& got) {
                            REQUIRE(frame < want.size());
                            INFO("recorded: " << want[frame]);
                            INFO("now:      " << got);
                            REQUIRE(same_line(got, want[frame]));
                            ++frame;
                          });
  CHECK(frame == want.size());
}
