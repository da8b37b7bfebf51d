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
  std::vector<double> y;       ///< one value per frame (or per x); NaN = no value (a gap)
  std::vector<double> x = {};  ///< empty: the index (frames)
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
/// A line plot of series over x (series[k].x, or the index when it is empty) as SVG; with
/// `log_axes` both axes are logarithmic (values <= 0 are left out) with ticks at the decades,
/// as a plot of time against input size wants.
inline void write_svg_xy(const std::string& path, const std::string& title,
                         const std::string& x_label, const std::string& y_label,
                         const std::vector<Series>& series, bool log_axes) {
  constexpr double W = 760, H = 360, L = 64, R = 150, T = 36, B = 44;
  const auto fx = [&](double v) { return log_axes ? (v > 0 ? std::log10(v) : NAN) : v; };
  const auto x_of = [](const Series& s, std::size_t i) {
    return s.x.empty() ? static_cast<double>(i) : s.x[i];
  };
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo;
  double lo = xlo, hi = -xlo;
  for (const auto& s : series) {
    for (std::size_t i = 0; i < s.y.size(); ++i) {
      const double x = fx(x_of(s, i)), v = fx(s.y[i]);
      if (std::isfinite(x) && std::isfinite(v)) {
        xlo = std::min(xlo, x);
        xhi = std::max(xhi, x);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  }
  if (!std::isfinite(lo)) {
    lo = xlo = 0.0;
    hi = xhi = 1.0;
  }
  if (log_axes) {
    lo = std::floor(lo);
    hi = std::ceil(hi);
    xlo = std::floor(xlo);
    xhi = std::ceil(xhi);
  } else {
    lo = std::min(lo, 0.0);
    hi *= 1.05;
  }
  if (hi <= lo)
    hi = lo + 1.0;
  if (xhi <= xlo)
    xhi = xlo + 1.0;
  const auto X = [&](double x) { return L + (W - L - R) * (x - xlo) / (xhi - xlo); };
  const auto Y = [&](double v) { return T + (H - T - B) * (1.0 - (v - lo) / (hi - lo)); };
  const auto label = [&](double v) { return log_axes ? std::pow(10.0, v) : v; };
  std::ofstream out(path);
  if (!out)
    throw std::runtime_error(path + ": cannot write");
  char buf[256];
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" "
         "fill=\"white\"/>\n<text x=\""
      << L << "\" y=\"22\" font-size=\"15\">" << svg_escape(title) << "</text>\n";
  const int yticks = log_axes ? static_cast<int>(hi - lo) : 4;
  for (int k = 0; k <= yticks; ++k) {  // horizontal grid and y ticks
    const double v = lo + (hi - lo) * k / yticks;
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%g\" y1=\"%.1f\" x2=\"%g\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                  "<text x=\"%g\" y=\"%.1f\" text-anchor=\"end\">%.3g</text>\n",
                  L, Y(v), W - R, Y(v), L - 6, Y(v) + 4, label(v));
    out << buf;
  }
  const int xticks = log_axes ? static_cast<int>(xhi - xlo) : 5;
  for (int k = 0; k <= xticks; ++k) {  // x ticks
    double x = xlo + (xhi - xlo) * k / xticks;
    if (!log_axes && series.size() > 0 && series[0].x.empty())
      x = std::round(x);
    std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%g\" text-anchor=\"middle\">%.3g</text>\n",
                  X(x), H - B + 16, label(x));
    out << buf;
  }
  out << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 8 << "\" text-anchor=\"middle\">"
      << svg_escape(x_label) << "</text>\n<text x=\"14\" y=\"" << (T + H - B) / 2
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
      const double x = fx(x_of(series[s], i)), v = fx(series[s].y[i]);
      if (!std::isfinite(x) || !std::isfinite(v)) {
        pen = false;
        continue;
      }
      std::snprintf(buf, sizeof buf, "%c%.1f %.1f ", pen ? 'L' : 'M', X(x), Y(v));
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
  out.flush();
  if (!out)
    throw std::runtime_error(path + ": cannot write");
}

/// Per-frame series (x = the frame index) on linear axes.
inline void write_svg_plot(const std::string& path, const std::string& title,
                           const std::string& y_label, const std::vector<Series>& series) {
  write_svg_xy(path, title, "frame", y_label, series, false);
}

}  // namespace handpose::examples
