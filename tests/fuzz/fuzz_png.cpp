// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the PNG loader on arbitrary bytes must either return or throw
// std::exception: no crash, hang or huge allocation (.ci/run runs it briefly).
#include <cstddef>
#include <cstdint>
#include <exception>
#include <span>
#include <string>

#include <io/png.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto img = handpose::io::decode_png(std::span<const std::uint8_t>(data, size), "fuzz");
    (void)img;
  } catch (const std::exception&) {
    // a clear error is the right answer to a broken file
  }
  return 0;
}
