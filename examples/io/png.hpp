// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// A PNG reader for depth images (examples and tests only: the library has no I/O), with its
// own inflate so the examples need no image library. Grey, grey + alpha, RGB and RGBA at 8 or
// 16 bits, not interlaced: what depth datasets ship (16-bit grey in mm or 1/5000 m; NYU's
// 8-bit RGB with depth = G * 256 + B). Every malformed input throws std::runtime_error naming
// the file and what is wrong; CRCs and the zlib checksum are checked.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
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

/// DEFLATE (RFC 1951) inside a zlib wrapper (RFC 1950).
class Inflater {
 public:
  Inflater(std::span<const std::uint8_t> in, std::string name) : in_(in), name_(std::move(name)) {}

  /// Inflates the whole stream; more output than `limit` bytes is an error (a bomb). The
  /// output is reserved at `limit` once (no growth by doubling), so the caller bounds it.
  std::vector<std::uint8_t> run(std::size_t limit) {
    limit_ = limit;
    out_.reserve(limit);
    if (in_.size() < 6)
      fail("zlib stream too short");
    const unsigned cmf = in_[0], flg = in_[1];
    if ((cmf & 15u) != 8 || ((cmf << 8) | flg) % 31 != 0)
      fail("not a zlib deflate stream");
    if (flg & 32u)
      fail("zlib preset dictionary not supported");
    pos_ = 2;
    for (bool last = false; !last;) {
      last = bits(1) != 0;
      switch (bits(2)) {
        case 0:
          stored();
          break;
        case 1:
          fixed();
          break;
        case 2:
          dynamic();
          break;
        default:
          fail("invalid deflate block type");
      }
    }
    // Adler-32 of the output, big-endian, after the byte-aligned end.
    bit_count_ = 0;
    if (pos_ + 4 > in_.size())
      fail("zlib checksum missing");
    std::uint32_t a = 1, b = 0;
    for (const std::uint8_t v : out_) {
      a = (a + v) % 65521u;
      b = (b + a) % 65521u;
    }
    const std::uint32_t want = (std::uint32_t{in_[pos_]} << 24) |
                               (std::uint32_t{in_[pos_ + 1]} << 16) |
                               (std::uint32_t{in_[pos_ + 2]} << 8) | in_[pos_ + 3];
    if (want != ((b << 16) | a))
      fail("zlib checksum mismatch (corrupt image data)");
    return std::move(out_);
  }

 private:
  struct Huffman {
    std::array<std::uint16_t, 16> count{};
    std::vector<std::uint16_t> symbol;
  };

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(name_ + ": " + what);
  }

  unsigned bits(int n) {
    while (bit_count_ < n) {
      if (pos_ >= in_.size())
        fail("image data ends early (truncated file?)");
      bit_buf_ |= std::uint32_t{in_[pos_++]} << bit_count_;
      bit_count_ += 8;
    }
    const unsigned v = bit_buf_ & ((1u << n) - 1u);
    bit_buf_ >>= n;
    bit_count_ -= n;
    return v;
  }

  void stored() {
    bit_buf_ = 0;
    bit_count_ = 0;
    if (pos_ + 4 > in_.size())
      fail("stored block header truncated");
    const unsigned len = in_[pos_] | (unsigned{in_[pos_ + 1]} << 8);
    const unsigned nlen = in_[pos_ + 2] | (unsigned{in_[pos_ + 3]} << 8);
    pos_ += 4;
    if ((len ^ 0xffffu) != nlen)
      fail("stored block length check failed");
    if (pos_ + len > in_.size())
      fail("stored block truncated");
    if (out_.size() + len > limit_)
      fail("image data longer than its header says");
    out_.insert(out_.end(), in_.begin() + static_cast<std::ptrdiff_t>(pos_),
                in_.begin() + static_cast<std::ptrdiff_t>(pos_ + len));
    pos_ += len;
  }

  Huffman build(std::span<const std::uint8_t> lengths) {
    Huffman h;
    h.symbol.assign(lengths.size(), 0);
    for (const std::uint8_t l : lengths)
      ++h.count[l];
    h.count[0] = 0;
    int left = 1;
    for (int len = 1; len < 16; ++len) {
      left = 2 * left - h.count[static_cast<std::size_t>(len)];
      if (left < 0)
        fail("over-subscribed Huffman code");
    }
    std::array<std::uint16_t, 16> offs{};
    for (std::size_t len = 1; len < 15; ++len)
      offs[len + 1] = static_cast<std::uint16_t>(offs[len] + h.count[len]);
    for (std::size_t s = 0; s < lengths.size(); ++s) {
      if (lengths[s] != 0)
        h.symbol[offs[lengths[s]]++] = static_cast<std::uint16_t>(s);
    }
    return h;
  }

  int decode(const Huffman& h) {
    int code = 0, first = 0, index = 0;
    for (std::size_t len = 1; len < 16; ++len) {
      code |= static_cast<int>(bits(1));
      const int count = h.count[len];
      if (code - count < first)
        return h.symbol[static_cast<std::size_t>(index + (code - first))];
      index += count;
      first = (first + count) << 1;
      code <<= 1;
    }
    fail("invalid Huffman code");
  }

  void codes(const Huffman& lit, const Huffman& dist) {
    static constexpr std::uint16_t len_base[29] = {3,  4,  5,  6,   7,   8,   9,   10,  11, 13,
                                                   15, 17, 19, 23,  27,  31,  35,  43,  51, 59,
                                                   67, 83, 99, 115, 131, 163, 195, 227, 258};
    static constexpr std::uint8_t len_extra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                                   2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
    static constexpr std::uint16_t dist_base[30] = {
        1,   2,   3,   4,   5,   7,    9,    13,   17,   25,   33,   49,   65,    97,    129,
        193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
    static constexpr std::uint8_t dist_extra[30] = {0, 0, 0,  0,  1,  1,  2,  2,  3,  3,
                                                    4, 4, 5,  5,  6,  6,  7,  7,  8,  8,
                                                    9, 9, 10, 10, 11, 11, 12, 12, 13, 13};
    for (;;) {
      const int sym = decode(lit);
      if (sym < 256) {
        if (out_.size() >= limit_)
          fail("image data longer than its header says");
        out_.push_back(static_cast<std::uint8_t>(sym));
      } else if (sym == 256) {
        return;
      } else {
        const int s = sym - 257;
        if (s >= 29)
          fail("invalid length code");
        const std::size_t len = len_base[s] + bits(len_extra[s]);
        const int d = decode(dist);
        if (d >= 30)
          fail("invalid distance code");
        const std::size_t back = dist_base[d] + bits(dist_extra[d]);
        if (back > out_.size())
          fail("distance before the start of the data");
        if (out_.size() + len > limit_)
          fail("image data longer than its header says");
        const std::size_t from = out_.size() - back;
        for (std::size_t k = 0; k < len; ++k)
          out_.push_back(out_[from + k]);  // may overlap what it writes
      }
    }
  }

  void fixed() {
    std::array<std::uint8_t, 288> l{};
    for (std::size_t s = 0; s < 288; ++s)
      l[s] = s < 144 ? 8 : (s < 256 ? 9 : (s < 280 ? 7 : 8));
    std::array<std::uint8_t, 30> d{};
    d.fill(5);
    codes(build(l), build(d));
  }

  void dynamic() {
    const unsigned nlen = bits(5) + 257, ndist = bits(5) + 1, ncode = bits(4) + 4;
    if (nlen > 286 || ndist > 30)
      fail("bad dynamic block counts");
    static constexpr std::uint8_t order[19] = {16, 17, 18, 0, 8,  7, 9,  6, 10, 5,
                                               11, 4,  12, 3, 13, 2, 14, 1, 15};
    std::array<std::uint8_t, 19> cl{};
    for (unsigned k = 0; k < ncode; ++k)
      cl[order[k]] = static_cast<std::uint8_t>(bits(3));
    const Huffman lencode = build(cl);
    std::vector<std::uint8_t> lengths(nlen + ndist, 0);
    for (std::size_t k = 0; k < lengths.size();) {
      const int sym = decode(lencode);
      if (sym < 16) {
        lengths[k++] = static_cast<std::uint8_t>(sym);
        continue;
      }
      std::uint8_t value = 0;
      std::size_t repeat = 0;
      if (sym == 16) {
        if (k == 0)
          fail("repeat with no previous length");
        value = lengths[k - 1];
        repeat = 3 + bits(2);
      } else if (sym == 17) {
        repeat = 3 + bits(3);
      } else {
        repeat = 11 + bits(7);
      }
      if (k + repeat > lengths.size())
        fail("too many code lengths");
      for (std::size_t r = 0; r < repeat; ++r)
        lengths[k++] = value;
    }
    if (lengths[256] == 0)
      fail("no end-of-block code");
    codes(build(std::span(lengths).first(nlen)), build(std::span(lengths).subspan(nlen)));
  }

  std::span<const std::uint8_t> in_;
  std::string name_;
  std::size_t pos_ = 0;
  std::uint32_t bit_buf_ = 0;
  int bit_count_ = 0;
  std::vector<std::uint8_t> out_;
  std::size_t limit_ = 0;
};

inline std::uint32_t crc32(std::span<const std::uint8_t> data) {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k)
        c = (c & 1u) ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xffffffffu;
  for (const std::uint8_t v : data)
    c = table[(c ^ v) & 0xffu] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

inline std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         p[3];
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
  std::vector<std::uint8_t> idat;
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
      idat.insert(idat.end(), body.begin(), body.end());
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
  if (h * (stride + 1) > max_inflate_ratio * idat.size() + 1024)
    fail("image data too short for a " + std::to_string(img.width) + " x " +
         std::to_string(img.height) + " image");
  std::vector<std::uint8_t> raw = detail::Inflater(idat, name).run(h * (stride + 1));
  if (raw.size() != h * (stride + 1))
    fail("image data has the wrong size for its header");
  // Undo the per-row filters in place (each row: filter byte, then the row).
  std::vector<std::uint8_t> prev(stride, 0);
  img.samples.resize(h * static_cast<std::size_t>(img.width) *
                     static_cast<std::size_t>(img.channels));
  for (std::size_t y = 0; y < h; ++y) {
    std::uint8_t* row = raw.data() + y * (stride + 1) + 1;
    const unsigned filter = row[-1];
    for (std::size_t x = 0; x < stride; ++x) {
      const int a = x >= bpp ? row[x - bpp] : 0;
      const int b = prev[x];
      const int c = x >= bpp ? prev[x - bpp] : 0;
      int v = row[x];
      switch (filter) {
        case 0:
          break;
        case 1:
          v += a;
          break;
        case 2:
          v += b;
          break;
        case 3:
          v += (a + b) / 2;
          break;
        case 4: {
          const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
          v += (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
          break;
        }
        default:
          fail("bad row filter " + std::to_string(filter));
      }
      row[x] = static_cast<std::uint8_t>(v);
    }
    std::copy(row, row + stride, prev.begin());
    std::uint16_t* out =
        img.samples.data() + y * stride / (static_cast<std::size_t>(img.bit_depth) / 8);
    if (img.bit_depth == 8) {
      for (std::size_t x = 0; x < stride; ++x)
        out[x] = row[x];
    } else {
      for (std::size_t x = 0; x < stride / 2; ++x)
        out[x] = static_cast<std::uint16_t>((row[2 * x] << 8) | row[2 * x + 1]);
    }
  }
  return img;
}

/// Reads a PNG file (see decode_png).
inline Image read_png(const std::string& path, const PngLimits& limits = {}) {
  const std::vector<std::uint8_t> file = detail::read_file(path);
  return decode_png(file, path, limits);
}

/// Encodes 8-bit RGB (channels = 3) or grey (channels = 1) pixels, row-major, as a PNG with
/// stored (uncompressed) deflate blocks: simple and exact, for snapshots and tests.
inline std::vector<std::uint8_t> encode_png(int width, int height, int channels,
                                            std::span<const std::uint8_t> pixels) {
  if (width <= 0 || height <= 0 || (channels != 1 && channels != 3) ||
      pixels.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) *
                           static_cast<std::size_t>(channels))
    throw std::invalid_argument("encode_png: pixels do not match width x height x channels");
  std::vector<std::uint8_t> out = {137, 80, 78, 71, 13, 10, 26, 10};
  const auto put32 = [](std::vector<std::uint8_t>& v, std::uint32_t x) {
    for (int k = 3; k >= 0; --k)
      v.push_back(static_cast<std::uint8_t>(x >> (8 * k)));
  };
  const auto chunk = [&](const char* type, const std::vector<std::uint8_t>& body) {
    put32(out, static_cast<std::uint32_t>(body.size()));
    const std::size_t start = out.size();
    out.insert(out.end(), type, type + 4);
    out.insert(out.end(), body.begin(), body.end());
    put32(out, detail::crc32(std::span(out).subspan(start)));
  };
  std::vector<std::uint8_t> ihdr;
  put32(ihdr, static_cast<std::uint32_t>(width));
  put32(ihdr, static_cast<std::uint32_t>(height));
  ihdr.insert(ihdr.end(), {8, static_cast<std::uint8_t>(channels == 3 ? 2 : 0), 0, 0, 0});
  chunk("IHDR", ihdr);
  // Rows with filter byte 0, in stored blocks of at most 65535 bytes, then Adler-32.
  std::vector<std::uint8_t> raw;
  const std::size_t stride = static_cast<std::size_t>(width) * static_cast<std::size_t>(channels);
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);
    const auto row = pixels.subspan(static_cast<std::size_t>(y) * stride, stride);
    raw.insert(raw.end(), row.begin(), row.end());
  }
  std::vector<std::uint8_t> z = {0x78, 0x01};
  for (std::size_t pos = 0; pos < raw.size() || pos == 0;) {
    const std::size_t len = std::min<std::size_t>(65535, raw.size() - pos);
    z.push_back(pos + len == raw.size() ? 1 : 0);
    z.insert(z.end(), {static_cast<std::uint8_t>(len), static_cast<std::uint8_t>(len >> 8),
                       static_cast<std::uint8_t>(~len), static_cast<std::uint8_t>(~len >> 8)});
    z.insert(z.end(), raw.begin() + static_cast<std::ptrdiff_t>(pos),
             raw.begin() + static_cast<std::ptrdiff_t>(pos + len));
    pos += len;
    if (len == 0)
      break;
  }
  std::uint32_t a = 1, b = 0;
  for (const std::uint8_t v : raw) {
    a = (a + v) % 65521u;
    b = (b + a) % 65521u;
  }
  put32(z, (b << 16) | a);
  chunk("IDAT", z);
  chunk("IEND", {});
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
