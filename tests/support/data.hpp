// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// Where the real sensor data lives: ../shared/data/real beside the clone (CI always has it;
// a missing file is a failure, never a skip).
#include <string>

#ifndef HANDPOSE_REAL_DATA_DIR
#error "HANDPOSE_REAL_DATA_DIR must be defined by the build"
#endif

namespace handpose::test {
inline std::string real_data(const std::string& relative) {
  return std::string(HANDPOSE_REAL_DATA_DIR) + "/" + relative;
}
}  // namespace handpose::test
