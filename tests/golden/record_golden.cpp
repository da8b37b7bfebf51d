// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// Records the golden traces:
//   build/tests/handpose_golden_record > tests/golden/golden_trace.txt
//       every frame of every synthetic sequence at every golden seed;
//   build/tests/handpose_golden_record --real ../shared/data/real > tests/golden/golden_real.txt
//       the real frames of golden_real.hpp.
// Re-record only in a commit that says why the results move (a reordered float sum), with the
// evaluate table before and after.
#include <cstring>
#include <iostream>

#include "golden/golden_real.hpp"
#include "golden/golden_trace.hpp"

int main(int argc, char** argv) {
  const auto all = handpose::synth::make_templates();
  const auto print = [](const std::string& line) { std::cout << line << '\n'; };
  if (argc == 3 && std::strcmp(argv[1], "--real") == 0) {
    handpose::test::golden_real_trace(argv[2], all, print);
  } else if (argc == 1) {
    for (const auto& sequence : handpose::synth::sequence_names()) {
      for (const auto seed : handpose::test::golden_seeds)
        handpose::test::golden_trace(sequence, seed, 0, all, print);
    }
  } else {
    std::cerr << "usage: handpose_golden_record [--real DIR]\n";
    return 2;
  }
  return std::cout.good() ? 0 : 1;
}
