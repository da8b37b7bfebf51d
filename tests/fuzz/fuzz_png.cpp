// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the PNG loader (and depth_to_cloud) on arbitrary bytes must either return or
// throw std::exception: no crash, hang or huge allocation (.ci/run runs it briefly).
#include <cstddef>
#include <cstdint>
#include <exception>
#include <span>
#include <string>

#include <io/depth.hpp>
#include <io/png.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto img = handpose::io::decode_png(std::span<const std::uint8_t>(data, size), "fuzz");
    // What decodes goes on to a cloud, in both encodings (most images are refused by one).
    for (const auto e : {handpose::io::DepthEncoding::u16, handpose::io::DepthEncoding::nyu}) {
      try {
        (void)handpose::io::depth_to_cloud(img, {.encoding = e});
      } catch (const std::exception&) {
      }
    }
  } catch (const std::exception&) {
    // a clear error is the right answer to a broken file
  }
  return 0;
}
