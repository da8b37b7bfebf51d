// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// The message a call throws, for tests that check what an error says.
#pragma once

#include <exception>
#include <string>

namespace handpose::test {

/// What `f()` throws as a std::exception, or "(nothing thrown)".
inline std::string message_of(auto&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

}  // namespace handpose::test
