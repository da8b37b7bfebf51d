// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// Records the golden trace: every frame of every synthetic sequence at every golden seed.
//   build/tests/handpose_golden_record > tests/golden/golden_trace.txt
// Re-record only in a commit that says why the results move (a reordered float sum), with the
// evaluate table before and after.
#include <iostream>

#include "golden/golden_trace.hpp"

int main() {
  const auto all = handpose::synth::make_templates();
  for (const auto& sequence : handpose::synth::sequence_names()) {
    for (const auto seed : handpose::test::golden_seeds)
      handpose::test::golden_trace(sequence, seed, 0, all,
                                   [](const std::string& line) { std::cout << line << '\n'; });
  }
  return std::cout.good() ? 0 : 1;
}
