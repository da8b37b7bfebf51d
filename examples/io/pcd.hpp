// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// A PCD reader (PCL's format) for the examples and tests (the library has no I/O): DATA
// ascii, binary and binary_compressed (LZF); the x y z fields as float or double among any
// others; holes kept as NaN so organised clouds keep their width x height layout. Malformed
// input throws std::runtime_error naming the file and what is wrong.

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace handpose::io {

struct Pcd {
  std::vector<Eigen::Vector3f> points;
  std::size_t width = 0;
  std::size_t height = 0;
};

/// LZF decompression (the format of liblzf, used by PCD's binary_compressed): a control byte
/// below 32 starts a run of ctrl + 1 literal bytes; otherwise it is a back reference of
/// length (ctrl >> 5) + 2 (7 means an extra length byte follows) at offset
/// ((ctrl & 31) << 8 | next byte) + 1 behind the output position.
inline std::vector<std::uint8_t> lzf_decompress(const std::uint8_t* in, std::size_t in_size,
                                                std::size_t out_size) {
  std::vector<std::uint8_t> out;
  out.reserve(out_size);
  std::size_t i = 0;
  while (i < in_size) {
    const unsigned ctrl = in[i++];
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (i + len > in_size)
        throw std::runtime_error("lzf: literal run past the end of the input");
      out.insert(out.end(), in + i, in + i + len);
      i += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (i >= in_size)
          throw std::runtime_error("lzf: truncated length");
        len += in[i++];
      }
      len += 2;
      if (i >= in_size)
        throw std::runtime_error("lzf: truncated offset");
      const std::size_t back = ((ctrl & 31u) << 8 | in[i++]) + 1;
      if (back > out.size())
        throw std::runtime_error("lzf: reference before the start of the output");
      const std::size_t from = out.size() - back;
      for (std::size_t k = 0; k < len; ++k)
        out.push_back(out[from + k]);  // may overlap what it writes
    }
  }
  if (out.size() != out_size)
    throw std::runtime_error("lzf: decompressed size differs from the header's");
  return out;
}

/// Parses a PCD file held in memory; `path` names it in errors. Nothing is allocated before
/// the header's sizes are checked against what the file holds.
inline Pcd parse_pcd(const std::string& bytes, const std::string& path = "pcd") {
  Pcd pcd;
  std::vector<std::string> fields;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  std::size_t points = 0;
  std::string kind;
  std::size_t pos = 0, line_no = 0;
  const auto fail = [&](const std::string& what) { return std::runtime_error(path + ": " + what); };
  const auto fail_at = [&](const std::string& what) {
    return fail("line " + std::to_string(line_no) + ": " + what);
  };
  // The next line (without its end), or false at the end of the file.
  const auto next_line = [&](std::string& line) {
    if (pos >= bytes.size())
      return false;
    const std::size_t end = std::min(bytes.find('\n', pos), bytes.size());
    line.assign(bytes, pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    return true;
  };
  for (std::string line; next_line(line);) {
    if (line.empty() || line[0] == '#')
      continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    // A header value, read whole as what it is.
    const auto whole = [&](auto& out) {
      std::string w;
      if (!(ls >> w))
        throw fail_at(key + " needs a value");
      const auto [end, ec] = std::from_chars(w.data(), w.data() + w.size(), out);
      if (ec != std::errc() || end != w.data() + w.size())
        throw fail_at(key + " needs whole numbers, not '" + w + "'");
    };
    if (key == "FIELDS") {
      for (std::string f; ls >> f;)
        fields.push_back(f);
    } else if (key == "SIZE" || key == "COUNT") {
      auto& to = key == "SIZE" ? sizes : counts;
      while (ls >> std::ws, !ls.eof())
        whole(to.emplace_back());
    } else if (key == "TYPE") {
      for (char v; ls >> v;)
        types.push_back(v);
    } else if (key == "WIDTH") {
      whole(pcd.width);
    } else if (key == "HEIGHT") {
      whole(pcd.height);
    } else if (key == "POINTS") {
      whole(points);
    } else if (key == "DATA") {
      ls >> kind;
      break;
    }
  }
  if (kind.empty())
    throw fail("not a PCD file (no DATA line)");
  if (kind != "ascii" && kind != "binary" && kind != "binary_compressed")
    throw fail("unknown DATA kind '" + kind + "'");
  if (counts.empty())
    counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() ||
      counts.size() != fields.size()) {
    throw fail("FIELDS, SIZE, TYPE and COUNT disagree");
  }
  for (std::size_t f = 0; f < fields.size(); ++f) {
    if ((sizes[f] != 1 && sizes[f] != 2 && sizes[f] != 4 && sizes[f] != 8) || counts[f] < 1 ||
        counts[f] > 4096)
      throw fail("bad SIZE or COUNT of field " + fields[f]);
  }
  // Byte offset of each field in a record, and the column of each in an ASCII line.
  std::vector<std::size_t> offset(fields.size()), column(fields.size());
  std::size_t step = 0, columns = 0;
  for (std::size_t f = 0; f < fields.size(); ++f) {
    offset[f] = step;
    column[f] = columns;
    step += static_cast<std::size_t>(sizes[f] * counts[f]);
    columns += static_cast<std::size_t>(counts[f]);
  }
  int xyz[3] = {-1, -1, -1};
  for (std::size_t f = 0; f < fields.size(); ++f) {
    for (int a = 0; a < 3; ++a) {
      if (fields[f] == std::string(1, static_cast<char>('x' + a))) {
        if (types[f] != 'F' || (sizes[f] != 4 && sizes[f] != 8))
          throw fail("x y z must be floating point");
        xyz[a] = static_cast<int>(f);
      }
    }
  }
  if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)
    throw fail("no x y z fields");
  const auto value = [&](const std::uint8_t* p, int f) {
    if (sizes[static_cast<std::size_t>(f)] == 4) {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    double v;
    std::memcpy(&v, p, 8);
    return static_cast<float>(v);
  };
  if (pcd.height == 0)
    pcd.height = 1;
  if (pcd.width * pcd.height != points) {  // WIDTH x HEIGHT disagrees with POINTS: unorganised
    pcd.width = points;
    pcd.height = 1;
  }
  // No allocation beyond what the file can hold (a hostile POINTS line).
  const std::size_t left = bytes.size() - std::min(pos, bytes.size());
  const auto* data =
      reinterpret_cast<const std::uint8_t*>(bytes.data()) + std::min(pos, bytes.size());
  const auto too_many = [&] {
    return fail("truncated data (POINTS " + std::to_string(points) +
                " is more than the file holds)");
  };
  if (kind == "ascii" && points > left / (2 * std::max<std::size_t>(columns, 1)))
    throw too_many();
  if (kind == "binary" && step > 0 && points > left / step)
    throw too_many();
  if (step == 0 || points > (std::size_t{1} << 28))
    throw fail("bad POINTS or field sizes");
  std::uint32_t packed = 0, unpacked = 0;
  if (kind == "binary_compressed") {
    if (left < 8)
      throw fail("truncated compressed header");
    std::memcpy(&packed, data, 4);
    std::memcpy(&unpacked, data + 4, 4);
    if (left - 8 < packed)
      throw fail("truncated compressed data");
    // LZF expands at most about 132-fold; the header must agree with POINTS and SIZE.
    if (unpacked != points * step || unpacked > 133.0 * packed + 64.0)
      throw fail("compressed sizes do not fit the header");
  }
  pcd.points.resize(points);
  if (kind == "ascii") {
    std::string line;
    std::vector<std::string> tok(columns);
    for (std::size_t i = 0; i < points; ++i) {
      if (!next_line(line))
        throw fail("truncated data (" + std::to_string(i) + " of " + std::to_string(points) +
                   " points)");
      std::istringstream ls(line);
      for (auto& t : tok) {
        if (!(ls >> t))
          throw fail_at("short data line");
      }
      for (int a = 0; a < 3; ++a) {
        const std::string& t = tok[column[static_cast<std::size_t>(xyz[a])]];
        float v = 0.0f;
        const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
        if (ec != std::errc() || end != t.data() + t.size())
          throw fail_at("expected a number in field " + fields[static_cast<std::size_t>(xyz[a])] +
                        ", not '" + t + "'");
        pcd.points[i][a] = v;
      }
    }
  } else if (kind == "binary") {
    for (std::size_t i = 0; i < points; ++i) {
      for (int a = 0; a < 3; ++a)
        pcd.points[i][a] =
            value(data + i * step + offset[static_cast<std::size_t>(xyz[a])], xyz[a]);
    }
  } else {
    std::vector<std::uint8_t> unpacked_data;
    try {
      unpacked_data = lzf_decompress(data + 8, packed, unpacked);
    } catch (const std::runtime_error& e) {
      throw fail(std::string(e.what()) + " (corrupt binary_compressed data)");
    }
    // Field-major: all points' values of field 0, then field 1, ...
    for (int a = 0; a < 3; ++a) {
      const auto f = static_cast<std::size_t>(xyz[a]);
      const std::size_t base = offset[f] * points;
      const auto width = static_cast<std::size_t>(sizes[f] * counts[f]);
      for (std::size_t i = 0; i < points; ++i)
        pcd.points[i][a] = value(unpacked_data.data() + base + i * width, xyz[a]);
    }
  }
  return pcd;
}

/// Reads a PCD file. Memory: the file and the points (and, compressed, its unpacked data).
inline Pcd read_pcd(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in)
    throw std::runtime_error(path + ": cannot open");
  const std::streamoff size = in.tellg();
  if (size < 0)
    throw std::runtime_error(path + ": cannot read (not a regular file?)");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), size))
    throw std::runtime_error(path + ": cannot read");
  return parse_pcd(bytes, path);
}

}  // namespace handpose::io
