// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the PLY loader on arbitrary bytes must either return or throw
// std::exception: no crash, hang or huge allocation (.ci/run runs it briefly).
#include <cstddef>
#include <cstdint>
#include <exception>
#include <span>
#include <string>

#include <io/ply.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto pts = handpose::io::parse_ply(std::span<const std::uint8_t>(data, size), "fuzz");
    (void)pts;
  } catch (const std::exception&) {
    // a clear error is the right answer to a broken file
  }
  return 0;
}
