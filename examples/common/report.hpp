// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The pictures of a run (track_kinect --report): line plots as SVG and an index.html.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace handpose::examples {

struct Series {
  std::string name;
  std::vector<double> y;  ///< one value per frame; NaN = no value (a gap)
};

inline std::string svg_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

/// A line plot of series over frame numbers, with axes, ticks and a legend.
inline void write_svg_plot(const std::string& path, const std::string& title,
                           const std::string& y_label, const std::vector<Series>& series) {
  constexpr double W = 760, H = 360, L = 64, R = 150, T = 36, B = 44;
  std::size_t n = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& s : series) {
    n = std::max(n, s.y.size());
    for (const double v : s.y) {
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  }
  if (!std::isfinite(lo)) {
    lo = 0.0;
    hi = 1.0;
  }
  lo = std::min(lo, 0.0);
  if (hi <= lo)
    hi = lo + 1.0;
  hi *= 1.05;
  const double xs = n > 1 ? (W - L - R) / static_cast<double>(n - 1) : 0.0;
  const auto X = [&](std::size_t i) { return L + xs * static_cast<double>(i); };
  const auto Y = [&](double v) { return T + (H - T - B) * (1.0 - (v - lo) / (hi - lo)); };
  std::ofstream out(path);
  if (!out)
    throw std::runtime_error(path + ": cannot write");
  char buf[256];
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" "
         "fill=\"white\"/>\n<text x=\""
      << L << "\" y=\"22\" font-size=\"15\">" << svg_escape(title) << "</text>\n";
  for (int k = 0; k <= 4; ++k) {  // horizontal grid and y ticks
    const double v = lo + (hi - lo) * k / 4.0;
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%g\" y1=\"%.1f\" x2=\"%g\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                  "<text x=\"%g\" y=\"%.1f\" text-anchor=\"end\">%.3g</text>\n",
                  L, Y(v), W - R, Y(v), L - 6, Y(v) + 4, v);
    out << buf;
  }
  for (int k = 0; k <= 5 && n > 0; ++k) {  // x ticks
    const auto i = static_cast<std::size_t>(std::lround(static_cast<double>(n - 1) * k / 5.0));
    std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%g\" text-anchor=\"middle\">%zu</text>\n",
                  X(i), H - B + 16, i);
    out << buf;
  }
  out << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 8
      << "\" text-anchor=\"middle\">frame</text>\n<text x=\"14\" y=\"" << (T + H - B) / 2
      << "\" transform=\"rotate(-90 14 " << (T + H - B) / 2 << ")\" text-anchor=\"middle\">"
      << svg_escape(y_label) << "</text>\n<rect x=\"" << L << "\" y=\"" << T << "\" width=\""
      << W - L - R << "\" height=\"" << H - T - B << "\" fill=\"none\" stroke=\"#444\"/>\n";
  static const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                  "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  for (std::size_t s = 0; s < series.size(); ++s) {
    const char* c = colours[s % 10];
    std::string d;
    bool pen = false;
    for (std::size_t i = 0; i < series[s].y.size(); ++i) {
      const double v = series[s].y[i];
      if (!std::isfinite(v)) {
        pen = false;
        continue;
      }
      std::snprintf(buf, sizeof buf, "%c%.1f %.1f ", pen ? 'L' : 'M', X(i), Y(v));
      d += buf;
      pen = true;
    }
    out << "<path d=\"" << d << "\" fill=\"none\" stroke=\"" << c << "\" stroke-width=\"1.6\"/>\n";
    std::snprintf(buf, sizeof buf,
                  "<rect x=\"%g\" y=\"%g\" width=\"14\" height=\"4\" fill=\"%s\"/>"
                  "<text x=\"%g\" y=\"%g\">",
                  W - R + 12, T + 8 + 16.0 * static_cast<double>(s), c, W - R + 30,
                  T + 13 + 16.0 * static_cast<double>(s));
    out << buf << svg_escape(series[s].name) << "</text>\n";
  }
  out << "</svg>\n";
}

}  // namespace handpose::examples
