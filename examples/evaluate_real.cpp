// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// Real data as the judge: runs every frame of a labelled manifest (see common/manifest.hpp;
// ../shared/data/real/asl_kinect_dev/manifest.tsv) through a fresh HandPoseEstimator, as
// track_kinect runs one depth image, and prints a confusion table per label and overall.
//
//   evaluate_real MANIFEST.tsv [--gestures palm,gun,fist] [--scale S[,S...]] [--seed N]
//                 [--threads N] [--json FILE] [--min-right N] [--by fit|template]
//                 [--hands right|left|both] [--require-hand] [--log]
//
// The gesture is the hand track's label: the fitted hand's (--by fit, the default; the
// estimator fits each hand of --hands and keeps the one that explains the points better), whose
// finger states name the gesture among --gestures (or `other`); with --by template, the
// template the paper's matching chose. A frame is right when the
// gesture is its label; `pointing` also counts as right as `gun` when `pointing` is not among
// the gestures (the paper's set has no pointing). Frames
// labelled `other` are not scored: the table says what came back for them. --scale S multiplies
// the depth scale and the max depth (a hand S times as large, as far away); several scales run
// the set at each (a band: how steady the figure is), the table sums them and a line gives each
// scale's count and their mean. --min-right N exits with 1 when fewer than N frames are right
// (with several scales, on average); --require-hand, when a frame (of any label: every frame
// holds a hand) reports no hand track.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <map>
#include <numeric>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <handpose/fitting.hpp>
#include <handpose/matching.hpp>
#include <handpose/synth.hpp>

#include "common/args.hpp"
#include "common/manifest.hpp"
#include "common/synthetic.hpp"

namespace {

namespace ex = handpose::examples;

struct Options {
  std::string manifest;
  std::vector<std::string> gestures{"palm", "gun", "fist"};
  std::vector<double> scales{1.0};  ///< the set runs at each
  std::uint64_t seed = 1;
  int threads = 2;
  std::string json;
  long min_right = -1;
  bool require_hand = false;
  bool log = false;
  bool by_template = false;    ///< judge the template's label, not the fitted hand's gesture
  std::string hands = "both";  ///< the hands fitted: right, left or both
};

[[noreturn]] void fail(const std::string& msg, int code = 2) {
  std::fprintf(stderr, "evaluate_real: %s\n", msg.c_str());
  std::exit(code);
}

Options parse(int argc, char** argv) try {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc)
        fail("missing value after " + a);
      return argv[++i];
    };
    if (a == "--gestures") {
      o.gestures.clear();
      std::stringstream ss(value());
      for (std::string g; std::getline(ss, g, ',');)
        o.gestures.push_back(g);
    } else if (a == "--scale") {
      o.scales.clear();
      const std::string list = value();
      std::size_t from = 0;
      while (true) {  // "0.9,1.1": each item a number, an empty one refused
        const std::size_t comma = list.find(',', from);
        o.scales.push_back(ex::parse_number(a, list.substr(from, comma - from), 0.5, 2.0));
        if (comma == std::string::npos)
          break;
        from = comma + 1;
      }
    } else if (a == "--seed") {
      o.seed = ex::parse_integer(a, value(), std::uint64_t{0}, ~std::uint64_t{0});
    } else if (a == "--threads") {
      o.threads = ex::parse_integer(a, value(), 0, 256);
    } else if (a == "--json") {
      o.json = value();
    } else if (a == "--require-hand") {
      o.require_hand = true;
    } else if (a == "--min-right") {
      o.min_right = ex::parse_integer(a, value(), 0L, 1'000'000L);
    } else if (a == "--log") {
      o.log = true;
    } else if (a == "--hands") {
      o.hands = value();
      if (o.hands != "right" && o.hands != "left" && o.hands != "both")
        fail("--hands needs 'right', 'left' or 'both', not '" + o.hands + "'");
    } else if (a == "--by") {
      const std::string by = value();
      if (by != "fit" && by != "template")
        fail("--by needs 'fit' or 'template', not '" + by + "'");
      o.by_template = by == "template";
    } else if (a == "--help" || a == "-h") {
      std::printf(
          "usage: evaluate_real MANIFEST.tsv [--gestures a,b,...] [--scale S[,S...]] [--seed N]"
          " [--threads N] [--json FILE] [--min-right N] [--require-hand] [--by fit|template]"
          " [--hands right|left|both] [--log]\n");
      std::exit(0);
    } else if (!a.empty() && a[0] == '-') {
      fail("unknown option '" + a + "' (see --help)");
    } else if (o.manifest.empty()) {
      o.manifest = a;
    } else {
      fail("one manifest at a time");
    }
  }
  if (o.manifest.empty())
    fail("needs a manifest (see --help)");
  return o;
} catch (const std::invalid_argument& e) {
  fail(e.what());
}

/// One frame's outcome.
struct Outcome {
  std::string name, label, predicted, state, template_name, fingers, handedness;
  double at_scale = 1.0;  ///< the --scale it ran at
  double scale = std::nan("");
  std::optional<handpose::HandFitResiduals> fit;  ///< the fitted hand's, when there is one
  double rmse_mm = std::nan(""), score_mm = std::nan("");
  bool scored = false, right = false;
};

/// Counts per true label: frames, right, and what came back.
struct LabelRow {
  int frames = 0, right = 0;
  std::map<std::string, int> predicted;
};

std::string json_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '"' || c == '\\')
      out += '\\';
    out += c;
  }
  return out;
}

std::string json_number(double v) {
  if (!std::isfinite(v))
    return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

/// The fit's residuals as JSON fields (null without a fitted hand): data and model RMS [mm],
/// inlier share, coverage and forearm coverage.
std::string fit_fields(const std::optional<handpose::HandFitResiduals>& r) {
  const auto field = [](const char* name, double v) {
    return std::string(", \"") + name + "\": " + json_number(v);
  };
  const double none = std::nan("");
  return field("fit_rms_mm", r ? r->data_rms * 1e3 : none) +
         field("model_rms_mm", r ? r->model_rms * 1e3 : none) +
         field("inlier_share", r ? r->inlier_share : none) +
         field("coverage", r ? r->coverage : none) +
         field("arm_coverage", r ? r->arm_coverage : none);
}

std::string describe(const handpose::FingerStates& s) {
  std::string out;
  for (const auto f : s.fingers)
    out += handpose::finger_state_name(f)[0];
  return out + "/" + handpose::thumb_state_name(s.thumb);
}

/// One frame through a fresh estimator, its depth scale and max depth times `at_scale`.
Outcome run_frame(const ex::ManifestEntry& f, double at_scale, const handpose::TemplateSet& set,
                  const handpose::TemplateSet& left_set, handpose::EstimatorParams ep) {
  handpose::io::DepthParams dp = f.depth;
  dp.scale *= at_scale;
  dp.max_depth *= at_scale;
  Outcome out;
  out.name = f.name;
  out.label = f.label;
  out.at_scale = at_scale;
  try {
    const auto image = handpose::io::read_png(f.path);
    const auto cloud = handpose::io::depth_to_cloud(image, dp, f.path);
    ep.matcher.fit.view = handpose::FitView{dp.intrinsics.fx, dp.intrinsics.fy, dp.intrinsics.cx,
                                            dp.intrinsics.cy, image.width,      image.height};
    handpose::HandPoseEstimator est(set, ep);
    est.set_left_templates(left_set);
    const handpose::FrameResult& r = est.process(cloud.points);
    out.state = handpose::state_name(r.state);
    const handpose::Track* hand = r.track("hand");
    out.predicted = hand != nullptr ? hand->template_name : "none";
    if (hand != nullptr) {
      out.template_name = hand->matched_template;
      out.rmse_mm = hand->rmse * 1e3;
      out.score_mm = hand->score * 1e3;
      if (hand->hand) {
        const handpose::HandFit& fit = hand->hand->fit;
        out.handedness = handpose::handedness_name(fit.handedness);
        out.fingers = describe(hand->hand->fingers);
        out.scale = fit.scale;
        out.fit = fit.residuals;
      }
    }
  } catch (const std::exception& e) {
    fail(e.what(), 1);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  std::vector<ex::ManifestEntry> frames;
  try {
    frames = ex::read_manifest(o.manifest);
  } catch (const std::exception& e) {
    fail(e.what(), 1);
  }
  const bool has_pointing =
      std::find(o.gestures.begin(), o.gestures.end(), "pointing") != o.gestures.end();
  const handpose::TemplateSet set = ex::template_set_for("", handpose::synth::make_templates());
  handpose::synth::TemplateParams left;  // a left hand's templates, rendered of one
  left.handedness = handpose::Handedness::left;
  const handpose::TemplateSet left_set =
      ex::template_set_for("", handpose::synth::make_templates(left));
  handpose::EstimatorParams ep = ex::estimator_params_for("", o.seed, o.threads);
  ep.matcher.gestures = o.gestures;
  std::vector<Outcome> outcomes;
  std::map<std::string, LabelRow> rows;
  int scored = 0;
  std::vector<int> right_per_scale;
  ep.matcher.fit.label =
      o.by_template ? handpose::LabelSource::template_ : handpose::LabelSource::fitted;
  ep.matcher.fit.hands = o.hands == "right"  ? handpose::FitHands::right
                         : o.hands == "left" ? handpose::FitHands::left
                                             : handpose::FitHands::both;
  for (const double at_scale : o.scales) {
    right_per_scale.push_back(0);
    for (const auto& f : frames) {
      Outcome out = run_frame(f, at_scale, set, left_set, ep);
      out.scored = f.label != "other";
      out.right = out.predicted == f.label ||
                  (f.label == "pointing" && !has_pointing && out.predicted == "gun");
      LabelRow& row = rows[f.label];
      ++row.frames;
      ++row.predicted[out.predicted];
      if (out.scored) {
        ++scored;
        row.right += out.right ? 1 : 0;
        right_per_scale.back() += out.right ? 1 : 0;
      }
      if (o.log) {
        std::fprintf(stderr,
                     "%s at %.3g %s -> %s (%s; template %s, score %.1f mm; fit %s %s, scale %.2f, "
                     "%.1f mm)\n",
                     f.name.c_str(), at_scale, f.label.c_str(), out.predicted.c_str(),
                     out.state.c_str(), out.template_name.c_str(), out.score_mm,
                     out.handedness.c_str(), out.fingers.c_str(), out.scale,
                     out.fit ? out.fit->data_rms * 1e3 : std::nan(""));
      }
      outcomes.push_back(out);
    }
  }

  std::printf("%s: %zu frames, gestures", o.manifest.c_str(), frames.size());
  for (const auto& g : o.gestures)
    std::printf(" %s", g.c_str());
  std::printf(o.scales.size() > 1 ? ", scales" : ", scale");
  for (const double sc : o.scales)
    std::printf(" %.3g", sc);
  std::printf("\n\n%-10s %6s %6s  what came back\n", "label", "frames", "right");
  for (const auto& [label, row] : rows) {
    std::printf("%-10s %6d ", label.c_str(), row.frames);
    if (label == "other")
      std::printf("%6s ", "-");
    else
      std::printf("%6d ", row.right);
    for (const auto& [p, n] : row.predicted)
      std::printf(" %s %d", p.c_str(), n);
    std::printf("\n");
  }
  const int right = std::accumulate(right_per_scale.begin(), right_per_scale.end(), 0);
  const double share = scored > 0 ? 100.0 * right / scored : 0.0;
  std::printf("%-10s %6d %6d  (%.1f%%)\n", "all", scored, right, share);
  const double mean_right = static_cast<double>(right) / static_cast<double>(o.scales.size());
  if (o.scales.size() > 1) {
    std::printf("\nright per scale:");
    for (std::size_t k = 0; k < o.scales.size(); ++k)
      std::printf(" %.3g %d%s", o.scales[k], right_per_scale[k],
                  k + 1 < o.scales.size() ? "," : "");
    std::printf("; mean %.1f of %zu\n", mean_right,
                static_cast<std::size_t>(scored) / o.scales.size());
  }

  if (!o.json.empty()) {
    std::ofstream js(o.json);
    js << "{\"manifest\": \"" << json_escape(o.manifest) << "\", ";
    if (o.scales.size() == 1)
      js << "\"scale\": " << o.scales.front() << ", ";
    js << "\"scales\": [";
    for (std::size_t k = 0; k < o.scales.size(); ++k)
      js << (k ? ", " : "") << o.scales[k];
    js << "], \"right_per_scale\": [";
    for (std::size_t k = 0; k < right_per_scale.size(); ++k)
      js << (k ? ", " : "") << right_per_scale[k];
    js << "], \"seed\": " << o.seed << ", \"gestures\": [";
    for (std::size_t i = 0; i < o.gestures.size(); ++i)
      js << (i ? ", " : "") << '"' << json_escape(o.gestures[i]) << '"';
    js << "], \"scored\": " << scored << ", \"right\": " << right << ", \"labels\": {";
    bool first = true;
    for (const auto& [label, row] : rows) {
      js << (first ? "" : ", ") << '"' << json_escape(label) << "\": {\"frames\": " << row.frames
         << ", \"right\": " << row.right << ", \"predicted\": {";
      bool pf = true;
      for (const auto& [p, n] : row.predicted) {
        js << (pf ? "" : ", ") << '"' << json_escape(p) << "\": " << n;
        pf = false;
      }
      js << "}}";
      first = false;
    }
    js << "}, \"frames\": [";
    for (std::size_t i = 0; i < outcomes.size(); ++i) {
      const Outcome& u = outcomes[i];
      js << (i ? ",\n  " : "\n  ") << "{\"path\": \"" << json_escape(u.name) << "\", \"label\": \""
         << json_escape(u.label) << "\", \"at_scale\": " << u.at_scale << ", \"predicted\": \""
         << json_escape(u.predicted) << "\", \"state\": \"" << u.state
         << "\", \"rmse_mm\": " << json_number(u.rmse_mm)
         << ", \"score_mm\": " << json_number(u.score_mm) << ", \"template\": \""
         << json_escape(u.template_name) << "\", \"handedness\": \"" << u.handedness
         << "\", \"fingers\": \"" << u.fingers << "\", \"scale\": " << json_number(u.scale)
         << fit_fields(u.fit) << ", \"right\": " << (u.right ? "true" : "false") << "}";
    }
    js << "\n]}\n";
    if (!js)
      fail(o.json + ": cannot write", 1);
  }
  const auto handless = std::count_if(outcomes.begin(), outcomes.end(),
                                      [](const Outcome& u) { return u.predicted == "none"; });
  if (o.require_hand && handless > 0) {
    std::fprintf(stderr, "evaluate_real: %ld frames report no hand\n", static_cast<long>(handless));
    return 1;
  }
  if (o.min_right >= 0 && mean_right < static_cast<double>(o.min_right)) {
    std::fprintf(stderr, "evaluate_real: %.1f frames right, fewer than the floor of %ld\n",
                 mean_right, o.min_right);
    return 1;
  }
  return 0;
}
