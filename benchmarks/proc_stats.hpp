// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// Wall time and this process's resident memory (Linux /proc), for scaling and soak.

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>

namespace bench {

inline double now_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// A field of /proc/self/status in kB (VmRSS: resident now, VmHWM: the peak), or -1.
inline long status_kb(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string key = std::string(field) + ":";
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) == 0)
      return std::atol(line.c_str() + key.size());
  }
  return -1;
}

/// Resets VmHWM to the current resident size (Linux >= 4.0; ignored elsewhere).
inline void reset_peak() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
}

}  // namespace bench
