// SPDX-License-Identifier: BSD-3-Clause
// The readers' memory (issue 23): a file of about 64 MB decoded never takes more than about
// four times its decoded size, and a hostile header (sizes the data cannot hold) is refused
// before anything is allocated for it. Measured by counting every operator new of this
// program (its own executable: the counter replaces the global allocation functions).
#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <string>
#include <vector>

#include <io/pcd.hpp>
#include <io/ply.hpp>
#include <io/png.hpp>
#include <support/catch.hpp>

namespace {

std::atomic<std::size_t> g_current{0}, g_peak{0};

void* counted(std::size_t n) {
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr)
    throw std::bad_alloc();
  const std::size_t now = g_current += malloc_usable_size(p);
  for (std::size_t peak = g_peak; now > peak && !g_peak.compare_exchange_weak(peak, now);) {
  }
  return p;
}

void uncounted(void* p) noexcept {
  if (p == nullptr)
    return;
  g_current -= malloc_usable_size(p);
  std::free(p);
}

}  // namespace

void* operator new(std::size_t n) {
  return counted(n);
}
void* operator new[](std::size_t n) {
  return counted(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept {
  return operator new(n, t);
}
void operator delete(void* p) noexcept {
  uncounted(p);
}
void operator delete[](void* p) noexcept {
  uncounted(p);
}
void operator delete(void* p, std::size_t) noexcept {
  uncounted(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  uncounted(p);
}

namespace {

namespace io = handpose::io;

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("handpose_mem_" + name)).string();
}

void write_file(const std::string& path, const void* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  REQUIRE(out.good());
}

/// The most memory [bytes] held at once while `read` runs, beyond what was held before.
template <class Fn>
std::size_t peak_of(Fn&& read) {
  const std::size_t before = g_current;
  g_peak = before;
  read();
  return g_peak - before;
}

/// A PNG of `width` x `height` 16-bit grey zeros whose zlib stream is a run of the longest
/// DEFLATE matches: a decompression bomb (a few hundred kB for 4096 x 4096).
std::vector<std::uint8_t> zero_png_bomb(std::uint32_t width, std::uint32_t height) {
  const std::size_t raw = static_cast<std::size_t>(height) * (2 * std::size_t{width} + 1);
  std::vector<std::uint8_t> z = {0x78, 0x01};
  std::uint32_t bitbuf = 0;
  int nbits = 0;
  const auto put = [&](std::uint32_t code, int len, bool reversed) {  // Huffman codes: MSB first
    for (int k = 0; k < len; ++k) {
      const std::uint32_t bit = reversed ? (code >> (len - 1 - k)) & 1u : (code >> k) & 1u;
      bitbuf |= bit << nbits;
      if (++nbits == 8) {
        z.push_back(static_cast<std::uint8_t>(bitbuf));
        bitbuf = 0;
        nbits = 0;
      }
    }
  };
  put(1, 1, false);    // the last block
  put(1, 2, false);    // fixed Huffman codes
  put(0x30, 8, true);  // literal 0
  std::size_t done = 1;
  for (; raw - done >= 258; done += 258) {
    put(0xC5, 8, true);  // length 258 (code 285)
    put(0, 5, true);     // distance 1
  }
  for (; done < raw; ++done)
    put(0x30, 8, true);
  put(0, 7, true);  // end of block
  if (nbits > 0)
    z.push_back(static_cast<std::uint8_t>(bitbuf));
  const std::uint32_t a = 1, b = static_cast<std::uint32_t>(raw % 65521);  // Adler-32 of zeros
  const std::uint32_t adler = (b << 16) | a;
  for (int k = 3; k >= 0; --k)
    z.push_back(static_cast<std::uint8_t>(adler >> (8 * k)));
  std::vector<std::uint8_t> png = {137, 80, 78, 71, 13, 10, 26, 10};
  const auto put32 = [&](std::uint32_t v) {
    for (int k = 3; k >= 0; --k)
      png.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
  };
  const auto chunk = [&](const char* type, const std::vector<std::uint8_t>& body) {
    put32(static_cast<std::uint32_t>(body.size()));
    const std::size_t start = png.size();
    png.insert(png.end(), type, type + 4);
    png.insert(png.end(), body.begin(), body.end());
    put32(io::detail::crc32(std::span(png).subspan(start)));
  };
  std::vector<std::uint8_t> ihdr;
  for (const std::uint32_t v : {width, height})
    for (int k = 3; k >= 0; --k)
      ihdr.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
  ihdr.insert(ihdr.end(), {16, 0, 0, 0, 0});  // 16-bit grey
  chunk("IHDR", ihdr);
  chunk("IDAT", z);
  chunk("IEND", {});
  return png;
}

}  // namespace

TEST_CASE("PNG: decoding takes at most four times the decoded image", "[io][memory]") {
  // A 16-bit 4096 x 4096 decompression bomb within the pixel limit: 32 MiB of samples.
  const auto bomb = zero_png_bomb(4096, 4096);
  CHECK(bomb.size() < 300'000);
  const std::string path = temp_path("bomb.png");
  write_file(path, bomb.data(), bomb.size());
  io::Image img;
  const std::size_t peak = peak_of([&] { img = io::read_png(path); });
  REQUIRE(img.width == 4096);
  REQUIRE(img.height == 4096);
  CHECK(std::all_of(img.samples.begin(), img.samples.end(), [](auto v) { return v == 0; }));
  const std::size_t decoded = img.samples.size() * sizeof(std::uint16_t);
  CHECK(peak <= 4 * decoded);
  // 8192 x 8192 is past the default limit: refused from its header, nothing decoded.
  const auto big = zero_png_bomb(8192, 8192);
  write_file(path, big.data(), big.size());
  const std::size_t refused =
      peak_of([&] { CHECK_THROWS_WITH(io::read_png(path), Contains("PngLimits::max_pixels")); });
  CHECK(refused <= 2 * big.size() + (1u << 20));
  // It decodes when the limit is raised for it, still within four times its size.
  io::PngLimits larger;
  larger.max_pixels = std::int64_t{1} << 26;
  const std::size_t peak_big = peak_of([&] { img = io::read_png(path, larger); });
  CHECK(img.width == 8192);
  CHECK(peak_big <= 4 * img.samples.size() * sizeof(std::uint16_t));
  // A header whose data is far too short for it (more than DEFLATE can expand) is refused
  // before the rows are allocated.
  auto lying = zero_png_bomb(64, 64);
  lying[18] = 0x10;  // width 4096 (0x1000): the IHDR's CRC is fixed below
  lying[19] = 0x00;
  lying[22] = 0x10;  // height 4096
  lying[23] = 0x00;
  const std::uint32_t crc = io::detail::crc32(std::span(lying).subspan(12, 17));
  for (int k = 0; k < 4; ++k)
    lying[29 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc >> (8 * (3 - k)));
  write_file(path, lying.data(), lying.size());
  const std::size_t short_peak =
      peak_of([&] { CHECK_THROWS_WITH(io::read_png(path), Contains("image data too short")); });
  CHECK(short_peak < (1u << 20));
}

TEST_CASE("PLY and PCD: reading takes at most four times the decoded points", "[io][memory]") {
  // 5.6 million points: 64 MiB decoded.
  const std::size_t n = (64u << 20) / sizeof(Eigen::Vector3f);
  std::vector<Eigen::Vector3f> pts(n);
  for (std::size_t i = 0; i < n; ++i)
    pts[i] = Eigen::Vector3f(0.001f * static_cast<float>(i % 1000),
                             0.001f * static_cast<float>(i / 1000 % 1000), 1.5f);
  const std::size_t decoded = n * sizeof(Eigen::Vector3f);
  const std::string ply = temp_path("big.ply");
  io::write_ply(ply, pts);
  std::vector<Eigen::Vector3f> back;
  std::size_t peak = peak_of([&] { back = io::read_ply(ply); });
  REQUIRE(back.size() == n);
  CHECK(back[n - 1] == pts[n - 1]);
  CHECK(peak <= 4 * decoded);
  back = {};
  // The same points as a binary PCD.
  const std::string pcd = temp_path("big.pcd");
  {
    std::ofstream out(pcd, std::ios::binary);
    out << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " << n
        << "\nHEIGHT 1\nPOINTS " << n << "\nDATA binary\n";
    out.write(reinterpret_cast<const char*>(pts.data()), static_cast<std::streamsize>(decoded));
  }
  pts = {};
  io::Pcd cloud;
  peak = peak_of([&] { cloud = io::read_pcd(pcd); });
  REQUIRE(cloud.points.size() == n);
  CHECK(peak <= 4 * decoded);
  cloud = {};
  // Hostile headers: counts the data cannot hold are refused before they are allocated.
  const std::string header_only = temp_path("header.ply");
  const std::string lying_ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n" +
      std::string(24, '\0');
  write_file(header_only, lying_ply.data(), lying_ply.size());
  CHECK(peak_of([&] { CHECK_THROWS(io::read_ply(header_only)); }) < (1u << 20));
  const std::string lying_pcd =
      std::string(
          "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 268435455\nDATA binary_compressed\n") +
      std::string("\x04\x00\x00\x00\xf4\xff\xff\xbf\x00\x00\x00\x00", 12);
  const std::string header_pcd = temp_path("header.pcd");
  write_file(header_pcd, lying_pcd.data(), lying_pcd.size());
  CHECK(peak_of([&] { CHECK_THROWS(io::read_pcd(header_pcd)); }) < (1u << 20));
}
