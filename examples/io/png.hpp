// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// PNG through libpng (examples and tests only: the library has no I/O). Reads grey, grey +
// alpha, RGB and RGBA at 8 or 16 bits, not interlaced: what depth datasets ship (16-bit grey
// in mm or 1/5000 m; NYU's 8-bit RGB with depth = G * 256 + B); writes 8-bit grey or RGB,
// compressed. The header is checked first, so a file's size bounds the memory its image may
// take; every malformed input throws std::runtime_error naming the file and what is wrong
// (libpng checks the CRCs and the zlib checksum).

#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace handpose::io {

/// A decoded image: samples row-major, channels interleaved, widened to 16 bits (8-bit
/// samples keep their 0..255 values).
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;   ///< 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA
  int bit_depth = 0;  ///< 8 or 16, as stored
  std::vector<std::uint16_t> samples;
  [[nodiscard]] std::uint16_t at(int x, int y, int c = 0) const {
    return samples[(static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                    static_cast<std::size_t>(x)) *
                       static_cast<std::size_t>(channels) +
                   static_cast<std::size_t>(c)];
  }
};

namespace detail {

/// Reads a whole file into memory of exactly its size; throws naming it when it cannot be
/// opened or read.
inline std::vector<std::uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in)
    throw std::runtime_error(path + ": cannot open");
  const std::streamoff size = in.tellg();
  if (size < 0)
    throw std::runtime_error(path + ": cannot read (not a regular file?)");
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), size))
    throw std::runtime_error(path + ": cannot read");
  return bytes;
}

/// The CRC-32 of PNG's chunks (zlib's).
inline std::uint32_t crc32(std::span<const std::uint8_t> data) {
  return static_cast<std::uint32_t>(
      ::crc32(0L, data.data(), static_cast<uInt>(data.size())));  // chunks are < 2^31 bytes
}

inline std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         p[3];
}

/// libpng's side of a decode or an encode: the bytes read from or written to, and the message
/// of the error that ended it. libpng reports errors by longjmp: nothing with a destructor
/// lives in a frame it jumps over.
struct PngIo {
  std::span<const std::uint8_t> in;
  std::size_t pos = 0;
  std::vector<std::uint8_t>* out = nullptr;
  char error[256] = {};
};
inline void png_on_error(png_structp png, png_const_charp message) {
  auto* io = static_cast<PngIo*>(png_get_error_ptr(png));
  std::snprintf(io->error, sizeof io->error, "%s", message);
  png_longjmp(png, 1);
}
inline void png_on_warning(png_structp, png_const_charp) {}  // ancillary matters are not errors
inline void png_on_read(png_structp png, png_bytep to, png_size_t n) {
  auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
  if (n > io->in.size() - io->pos)
    png_error(png, "truncated (the file ends early)");
  std::memcpy(to, io->in.data() + io->pos, n);
  io->pos += n;
}
inline void png_on_write(png_structp png, png_bytep from, png_size_t n) {
  auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
  bool grown = true;
  try {
    io->out->insert(io->out->end(), from, from + n);
  } catch (const std::bad_alloc&) {
    grown = false;  // the jump must not leave a handler
  }
  if (!grown)
    png_error(png, "out of memory");
}
inline void png_on_flush(png_structp) {}
// libpng's memory through operator new, where the examples' memory tests count it.
inline png_voidp png_on_malloc(png_structp, png_alloc_size_t n) {
  return ::operator new(n, std::nothrow);
}
inline void png_on_free(png_structp, png_voidp p) {
  ::operator delete(p);
}

}  // namespace detail

/// What decode_png() accepts: the pixels of a depth image, not a hostile header's gigabytes.
struct PngLimits {
  /// At most this many pixels: 2^24 (4096 x 4096) holds a depth image registered to a 4K
  /// colour camera, more than any depth sensor gives; raise it for larger images.
  std::int64_t max_pixels = std::int64_t{1} << 24;
};

/// DEFLATE's largest expansion: a 258-byte match costs at least two bits (RFC 1951).
inline constexpr std::size_t max_inflate_ratio = 1032;

/// Decodes a PNG held in memory; `name` is used in error messages. Memory: the decoded
/// image, its filtered rows (the same size again, plus a byte a row) and a copy of the
/// compressed data; image sizes past `limits` or past what the compressed data can hold are
/// refused before anything is decoded.
inline Image decode_png(std::span<const std::uint8_t> file, const std::string& name = "png",
                        const PngLimits& limits = {}) {
  static constexpr std::uint8_t signature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
  const auto fail = [&](const std::string& what) -> void {
    throw std::runtime_error(name + ": " + what);
  };
  if (file.size() < 8 || !std::equal(signature, signature + 8, file.begin()))
    fail("not a PNG file (bad signature)");
  Image img;
  int color = -1;
  std::size_t idat = 0;  // bytes of compressed image data
  bool ended = false;
  for (std::size_t pos = 8; !ended;) {
    if (pos + 12 > file.size())
      fail("truncated chunk (file ends before IEND)");
    const std::uint32_t len = detail::be32(file.data() + pos);
    if (len > file.size() - pos - 12)
      fail("truncated chunk (file ends before IEND)");
    const auto type = file.subspan(pos + 4, 4);
    const auto body = file.subspan(pos + 8, len);
    if (detail::crc32(file.subspan(pos + 4, len + 4)) != detail::be32(file.data() + pos + 8 + len))
      fail("chunk CRC mismatch (corrupt file)");
    const std::string t(type.begin(), type.end());
    if (t == "IHDR") {
      if (len != 13)
        fail("bad IHDR");
      img.width = static_cast<int>(detail::be32(body.data()));
      img.height = static_cast<int>(detail::be32(body.data() + 4));
      img.bit_depth = body[8];
      color = body[9];
      if (body[10] != 0 || body[11] != 0)
        fail("unknown compression or filter method");
      if (body[12] != 0)
        fail("interlaced PNGs are not supported");
      if (img.width <= 0 || img.height <= 0 || img.width > 1 << 16 || img.height > 1 << 16)
        fail("bad image size");
      if (static_cast<std::int64_t>(img.width) * img.height > limits.max_pixels)
        fail(std::to_string(img.width) + " x " + std::to_string(img.height) +
             " pixels are more than the " + std::to_string(limits.max_pixels) +
             " allowed (PngLimits::max_pixels)");
    } else if (t == "IDAT") {
      idat += len;
    } else if (t == "IEND") {
      ended = true;
    } else if (t == "PLTE") {
      fail("palette PNGs are not depth images (not supported)");
    } else if ((type[0] & 32u) == 0) {
      fail("unknown critical chunk " + t);
    }
    pos += 12 + len;
  }
  if (color < 0)
    fail("no IHDR chunk");
  switch (color) {
    case 0:
      img.channels = 1;
      break;
    case 2:
      img.channels = 3;
      break;
    case 4:
      img.channels = 2;
      break;
    case 6:
      img.channels = 4;
      break;
    default:
      fail("unsupported colour type " + std::to_string(color));
  }
  if (img.bit_depth != 8 && img.bit_depth != 16)
    fail("unsupported bit depth " + std::to_string(img.bit_depth) + " (8 or 16 only)");
  const std::size_t bpp = static_cast<std::size_t>(img.channels * img.bit_depth / 8);
  const std::size_t stride = bpp * static_cast<std::size_t>(img.width);
  const auto h = static_cast<std::size_t>(img.height);
  if (h * (stride + 1) > max_inflate_ratio * idat + 1024)
    fail("image data too short for a " + std::to_string(img.width) + " x " +
         std::to_string(img.height) + " image");
  img.samples.resize(h * static_cast<std::size_t>(img.width) *
                     static_cast<std::size_t>(img.channels));
  std::vector<std::uint8_t> row(stride);
  detail::PngIo io{file, 0, nullptr, {}};
  png_structp png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, &io, detail::png_on_error,
                                             detail::png_on_warning, nullptr, detail::png_on_malloc,
                                             detail::png_on_free);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw std::bad_alloc();
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    fail(io.error);
  }
  png_set_read_fn(png, &io, detail::png_on_read);
  png_read_info(png, info);
  for (std::size_t y = 0; y < h; ++y) {
    png_read_row(png, row.data(), nullptr);
    std::uint16_t* out =
        img.samples.data() + y * stride / (static_cast<std::size_t>(img.bit_depth) / 8);
    if (img.bit_depth == 8) {
      for (std::size_t x = 0; x < stride; ++x)
        out[x] = row[x];
    } else {  // PNG's 16-bit samples are big-endian
      for (std::size_t x = 0; x < stride / 2; ++x)
        out[x] = static_cast<std::uint16_t>((row[2 * x] << 8) | row[2 * x + 1]);
    }
  }
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return img;
}

/// Reads a PNG file (see decode_png).
inline Image read_png(const std::string& path, const PngLimits& limits = {}) {
  const std::vector<std::uint8_t> file = detail::read_file(path);
  return decode_png(file, path, limits);
}

/// Encodes 8-bit RGB (channels = 3) or grey (channels = 1) pixels, row-major, as a PNG
/// (zlib's default compression).
/// @throws std::invalid_argument when the pixels do not match the size
inline std::vector<std::uint8_t> encode_png(int width, int height, int channels,
                                            std::span<const std::uint8_t> pixels) {
  if (width <= 0 || height <= 0 || (channels != 1 && channels != 3) ||
      pixels.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) *
                           static_cast<std::size_t>(channels))
    throw std::invalid_argument("encode_png: pixels do not match width x height x channels");
  std::vector<std::uint8_t> out;
  detail::PngIo io{{}, 0, &out, {}};
  png_structp png = png_create_write_struct_2(PNG_LIBPNG_VER_STRING, &io, detail::png_on_error,
                                              detail::png_on_warning, nullptr,
                                              detail::png_on_malloc, detail::png_on_free);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    throw std::bad_alloc();
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error(std::string("encode_png: ") + io.error);
  }
  png_set_write_fn(png, &io, detail::png_on_write, detail::png_on_flush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const std::size_t stride = static_cast<std::size_t>(width) * static_cast<std::size_t>(channels);
  for (int y = 0; y < height; ++y)
    png_write_row(png, pixels.data() + static_cast<std::size_t>(y) * stride);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

/// Writes encode_png()'s bytes to a file.
inline void write_png(const std::string& path, int width, int height, int channels,
                      std::span<const std::uint8_t> pixels) {
  const std::vector<std::uint8_t> bytes = encode_png(width, height, channels, pixels);
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  out.flush();
  if (!out)
    throw std::runtime_error(path + ": cannot write");
}

}  // namespace handpose::io
