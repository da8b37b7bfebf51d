// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// A PCD reader (PCL's format) for the examples and tests (the library has no I/O): DATA
// ascii, binary and binary_compressed (LZF); the x y z fields as float or double among any
// others; holes kept as NaN so organised clouds keep their width x height layout. Malformed
// input throws std::runtime_error naming the file and what is wrong.

#include <algorithm>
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

/// Parses a PCD file held in memory; `path` names it in errors.
inline Pcd parse_pcd(const std::string& bytes, const std::string& path = "pcd") {
  std::istringstream in(bytes, std::ios::binary);
  Pcd pcd;
  std::vector<std::string> fields;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  std::size_t points = 0;
  std::string kind;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    if (line.empty() || line[0] == '#')
      continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "FIELDS") {
      for (std::string f; ls >> f;)
        fields.push_back(f);
    } else if (key == "SIZE") {
      for (int v; ls >> v;)
        sizes.push_back(v);
    } else if (key == "TYPE") {
      for (char v; ls >> v;)
        types.push_back(v);
    } else if (key == "COUNT") {
      for (int v; ls >> v;)
        counts.push_back(v);
    } else if (key == "WIDTH") {
      ls >> pcd.width;
    } else if (key == "HEIGHT") {
      ls >> pcd.height;
    } else if (key == "POINTS") {
      ls >> points;
    } else if (key == "DATA") {
      ls >> kind;
      break;
    }
  }
  if (kind.empty())
    throw std::runtime_error(path + ": not a PCD file (no DATA line)");
  if (counts.empty())
    counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() ||
      counts.size() != fields.size()) {
    throw std::runtime_error(path + ": FIELDS, SIZE, TYPE and COUNT disagree");
  }
  for (std::size_t f = 0; f < fields.size(); ++f) {
    if ((sizes[f] != 1 && sizes[f] != 2 && sizes[f] != 4 && sizes[f] != 8) || counts[f] < 1 ||
        counts[f] > 4096)
      throw std::runtime_error(path + ": bad SIZE or COUNT of field " + fields[f]);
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
          throw std::runtime_error(path + ": x y z must be floating point");
        xyz[a] = static_cast<int>(f);
      }
    }
  }
  if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)
    throw std::runtime_error(path + ": no x y z fields");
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
  const auto left = static_cast<std::size_t>(
      bytes.size() - std::min<std::size_t>(bytes.size(), static_cast<std::size_t>(in.tellg())));
  if (kind == "ascii" ? points > left / (2 * std::max<std::size_t>(columns, 1))
                      : (kind == "binary" && step > 0 && points > left / step)) {
    throw std::runtime_error(path + ": truncated data (POINTS " + std::to_string(points) +
                             " is more than the file holds)");
  }
  if (step == 0 || points > (std::size_t{1} << 28))
    throw std::runtime_error(path + ": bad POINTS or field sizes");
  pcd.points.resize(points);
  if (kind == "ascii") {
    std::vector<std::string> tok(columns);
    for (std::size_t i = 0; i < points; ++i) {
      if (!std::getline(in, line))
        throw std::runtime_error(path + ": truncated data");
      std::istringstream ls(line);
      for (auto& t : tok) {
        if (!(ls >> t))
          throw std::runtime_error(path + ": short data line");
      }
      for (int a = 0; a < 3; ++a)
        pcd.points[i][a] = std::stof(tok[column[static_cast<std::size_t>(xyz[a])]]);
    }
  } else if (kind == "binary" || kind == "binary_compressed") {
    std::vector<std::uint8_t> raw((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
    std::vector<std::uint8_t> data;
    if (kind == "binary") {
      if (raw.size() < points * step)
        throw std::runtime_error(path + ": truncated data");
      for (std::size_t i = 0; i < points; ++i) {
        for (int a = 0; a < 3; ++a) {
          pcd.points[i][a] =
              value(raw.data() + i * step + offset[static_cast<std::size_t>(xyz[a])], xyz[a]);
        }
      }
    } else {
      if (raw.size() < 8)
        throw std::runtime_error(path + ": truncated compressed header");
      std::uint32_t packed = 0, unpacked = 0;
      std::memcpy(&packed, raw.data(), 4);
      std::memcpy(&unpacked, raw.data() + 4, 4);
      if (raw.size() < 8 + static_cast<std::size_t>(packed))
        throw std::runtime_error(path + ": truncated compressed data");
      // LZF expands at most about 132-fold; the header must agree with POINTS and SIZE.
      if (unpacked != points * step || unpacked > 133.0 * packed + 64.0)
        throw std::runtime_error(path + ": compressed sizes do not fit the header");
      data = lzf_decompress(raw.data() + 8, packed, unpacked);
      if (data.size() < points * step)
        throw std::runtime_error(path + ": compressed data too short");
      // Field-major: all points' values of field 0, then field 1, ...
      for (int a = 0; a < 3; ++a) {
        const auto f = static_cast<std::size_t>(xyz[a]);
        const std::size_t base = offset[f] * points;
        const auto width = static_cast<std::size_t>(sizes[f] * counts[f]);
        for (std::size_t i = 0; i < points; ++i)
          pcd.points[i][a] = value(data.data() + base + i * width, xyz[a]);
      }
    }
  } else {
    throw std::runtime_error(path + ": unknown DATA kind '" + kind + "'");
  }
  return pcd;
}

/// Reads a PCD file.
inline Pcd read_pcd(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw std::runtime_error(path + ": cannot open");
  return parse_pcd(
      std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()), path);
}

}  // namespace handpose::io
