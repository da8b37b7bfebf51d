// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// Accuracy against ground truth: runs HandPoseEstimator over the synthetic sequences and
// reports, per sequence, gesture accuracy, hand rotation / translation error (median, 95th
// percentile), object identification and translation error, RMSE, frame rate and per-stage
// time, as a table and (with --json FILE) as JSON.
//
//   evaluate [--sequences static,rotate,ball,bottle,gestures] [--seed N] [--hand-distance M]
//            [--noise-scale S] [--hand-scale S | --population N] [--left [--mirrored-left]]
//            [--frames N] [--threads N] [--json FILE] [--log]
//
// The sequences' hand is the standard one (the templates' own), or S times its size with
// --hand-scale, or with --population N each sequence runs once for each of N other hands
// (synth::population_hand of the seed: sizes 0.85-1.15, palm and finger proportions varied),
// pooled into one row. --left: the hand is a left one (the mirrored model), matched against
// templates rendered of a left hand (HandPoseEstimator::set_left_templates), or with
// --mirrored-left against the right hand's templates mirrored (the matcher's default).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <handpose/matching.hpp>
#include <handpose/synth.hpp>

#include "common/args.hpp"
#include "common/synthetic.hpp"

namespace {

struct Options {
  std::vector<std::string> sequences = handpose::synth::sequence_names();
  std::uint64_t seed = 1;
  double hand_distance = 1.8;
  double noise_scale = 1.0;
  double hand_scale = 1.0;
  int population = 0;          // > 0: that many hands of synth::population_hand
  bool left = false;           // a left hand
  bool mirrored_left = false;  // ... matched against the mirrored templates
  int frames = 0;
  int threads = 2;
  std::string json;
  bool log = false;  // one line per frame on stderr
};

[[noreturn]] void usage(const char* msg) {
  std::fprintf(stderr,
               "evaluate: %s\nusage: evaluate [--sequences a,b,...] [--seed N] [--hand-distance M]"
               " [--noise-scale S] [--hand-scale S | --population N] [--left [--mirrored-left]]"
               " [--frames N] [--threads N] [--json FILE] [--log]\n",
               msg);
  std::exit(2);
}

Options parse(int argc, char** argv) try {
  namespace ex = handpose::examples;
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc)
        usage(("missing value after " + a).c_str());
      return argv[++i];
    };
    if (a == "--sequences") {
      o.sequences.clear();
      std::stringstream ss(value());
      for (std::string s; std::getline(ss, s, ',');)
        o.sequences.push_back(s);
    } else if (a == "--seed") {
      o.seed = ex::parse_integer(a, value(), std::uint64_t{0}, ~std::uint64_t{0});
    } else if (a == "--hand-distance") {
      o.hand_distance = ex::parse_number(a, value(), 0.6, 3.7);  // the sequences' range
    } else if (a == "--noise-scale") {
      o.noise_scale = ex::parse_number(a, value(), 0.0, 10.0);
    } else if (a == "--hand-scale") {
      o.hand_scale = ex::parse_number(a, value(), 0.5, 2.0);
    } else if (a == "--population") {
      o.population = ex::parse_integer(a, value(), 1, 1000);
    } else if (a == "--left") {
      o.left = true;
    } else if (a == "--mirrored-left") {
      o.mirrored_left = true;
    } else if (a == "--frames") {
      o.frames = ex::parse_integer(a, value(), 0, 1'000'000);
    } else if (a == "--threads") {
      o.threads = ex::parse_integer(a, value(), 0, 256);
    } else if (a == "--json") {
      o.json = value();
    } else if (a == "--log") {
      o.log = true;
    } else {
      usage(("unknown option " + a).c_str());
    }
  }
  return o;
} catch (const std::invalid_argument& e) {
  usage(e.what());
}

using handpose::examples::percentile;

// JSON has no NaN: null.
std::string json_number(double v) {
  return std::isfinite(v) ? std::to_string(v) : "null";
}

struct Report : handpose::examples::Accuracy {
  std::string sequence;
  double planes = 0, clusters = 0, matching = 0, total = 0, first_ms = 0;
  std::vector<double> tracking_ms;
};

// The templates: the right hand's, and a left hand's (empty: the matcher mirrors the right's).
struct Templates {
  handpose::TemplateSet right, left;
};

void run_hand(const std::string& name, const handpose::HandDimensions& hand, const Options& o,
              const Templates& all, Report& r) {
  namespace hs = handpose::synth;
  namespace ex = handpose::examples;
  const auto seq = hs::make_sequence(
      name, {.seed = o.seed,
             .hand_distance = o.hand_distance,
             .noise_scale = o.noise_scale,
             .frames = o.frames,
             .hand = hand,
             .handedness = o.left ? handpose::Handedness::left : handpose::Handedness::right});
  handpose::HandPoseEstimator est(ex::template_set_for(name, all.right),
                                  ex::estimator_params_for(name, o.seed, o.threads));
  if (all.left.size() > 0)
    est.set_left_templates(ex::template_set_for(name, all.left));
  const bool first_hand = r.frames == 0;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const auto frame = seq.render(i);
    const auto& res = est.process(frame.points, seq.frames[i].time);
    if (i == 0 && first_hand) {
      r.first_ms = res.timings_ms.total;
    } else if (i > 0) {
      r.tracking_ms.push_back(res.timings_ms.total);
      r.planes += res.timings_ms.planes;
      r.clusters += res.timings_ms.clusters;
      r.matching += res.timings_ms.matching;
      r.total += res.timings_ms.total;
    }
    const auto& truth = seq.frames[i].truth;
    r.add(res, truth);
    if (o.log) {
      // frame, truth (gesture, touching), state, then per track: role, template, errors.
      std::fprintf(stderr, "%s %3zu truth %-14s%s state %-11s", name.c_str(), i,
                   truth.gesture.c_str(), truth.touching ? " touching" : "         ",
                   handpose::state_name(res.state));
      for (const auto& t : res.tracks) {
        const bool hand = t.role == "hand";
        const Eigen::Isometry3d& T = hand ? truth.T_camera_hand : truth.T_camera_object;
        const double mm = (t.T_camera_model.translation() - T.translation()).norm() * 1e3;
        std::fprintf(stderr, " | %s %s %.1f mm rmse %.2f mm score %.2f mm fit %.2f", t.role.c_str(),
                     t.template_name.c_str(), mm, t.rmse * 1e3, t.score * 1e3, t.fitness);
        if (t.hand)
          std::fprintf(stderr, " fitted %s %s scale %.2f keypoints %.1f mm",
                       handpose::handedness_name(t.hand->fit.handedness), t.hand->gesture.c_str(),
                       t.hand->fit.scale, hand ? r.keypoint_mm.back() : 0.0);
      }
      std::fprintf(stderr, "\n");
    }
  }
}

// The hands a run uses: the standard one at --hand-scale, or the --population.
std::vector<handpose::HandDimensions> hands_of(const Options& o) {
  std::vector<handpose::HandDimensions> out;
  for (int k = 0; k < o.population; ++k)
    out.push_back(handpose::synth::population_hand(o.seed, static_cast<std::size_t>(k)));
  if (out.empty()) {
    out.emplace_back();
    out.back().scale = o.hand_scale;
  }
  return out;
}

Report run(const std::string& name, const Options& o, const Templates& all) {
  Report r;
  r.sequence = name;
  for (const handpose::HandDimensions& hand : hands_of(o))
    run_hand(name, hand, o, all, r);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  namespace hs = handpose::synth;
  hs::TemplateParams tp;
  tp.distance = o.hand_distance;
  Templates templates{hs::make_templates(tp), {}};
  if (o.left && !o.mirrored_left) {
    tp.handedness = handpose::Handedness::left;
    templates.left = hs::make_templates(tp);
  }
  std::vector<Report> reports;
  std::printf("%-9s %6s %8s %8s %8s %8s %8s %8s %8s %9s %9s %8s %7s %9s %9s\n", "sequence",
              "frames", "accuracy", "fit_acc", "kp_med", "rot_med", "rot_p95", "tr_med", "tr_p95",
              "object_id", "obj_tr_med", "rmse_med", "fps", "track_med", "first_ms");
  for (const auto& name : o.sequences) {
    const Report r = run(name, o, templates);
    const double n = std::max(1, r.frames - 1);
    std::printf(
        "%-9s %6d %7.1f%% %7.1f%% %6.2fmm %7.2f° %7.2f° %6.2fmm %6.2fmm %9s %8.2fmm %6.2fmm "
        "%7.1f %7.2fms %7.1fms\n",
        name.c_str(), r.frames, 100.0 * r.correct / r.frames, 100.0 * r.fit_accuracy(),
        percentile(r.keypoint_mm, 0.5), percentile(r.rot_deg, 0.5), percentile(r.rot_deg, 0.95),
        percentile(r.trans_mm, 0.5), percentile(r.trans_mm, 0.95),
        r.object_mm.empty() ? "-" : (r.object_identified ? "yes" : "no"),
        percentile(r.object_mm, 0.5), percentile(r.rmse_mm, 0.5), 1000.0 * n / r.total,
        percentile(r.tracking_ms, 0.5), r.first_ms);
    std::printf(
        "          stages per tracking frame: planes %.2f ms, clusters %.2f ms, matching %.2f ms",
        r.planes / n, r.clusters / n, r.matching / n);
    if (r.touching > 0)
      std::printf("; interaction chosen in %d of %d touching frames", r.interaction_chosen,
                  r.touching);
    if (r.handed_frames > 0)
      std::printf("; handedness right in %d of %d fitted frames", r.handed_right, r.handed_frames);
    std::printf("\n");
    reports.push_back(r);
  }
  if (!o.json.empty()) {
    std::ofstream out(o.json);
    if (!out) {
      std::fprintf(stderr, "evaluate: cannot write %s\n", o.json.c_str());
      return 1;
    }
    out << "{\"seed\": " << o.seed << ", \"hand_distance\": " << o.hand_distance
        << ", \"noise_scale\": " << o.noise_scale << ", \"hand_scale\": " << o.hand_scale
        << ", \"population\": " << o.population << ", \"left\": " << (o.left ? "true" : "false")
        << ", \"mirrored_left\": " << (o.mirrored_left ? "true" : "false") << ", \"sequences\": [";
    for (std::size_t k = 0; k < reports.size(); ++k) {
      const Report& r = reports[k];
      const double n = std::max(1, r.frames - 1);
      out << (k ? ", " : "") << "{\"name\": \"" << r.sequence << "\", \"frames\": " << r.frames
          << ", \"gesture_accuracy\": " << static_cast<double>(r.correct) / r.frames
          << ", \"fit_gesture_accuracy\": " << json_number(r.fit_accuracy())
          << ", \"keypoint_error_mm_median\": " << json_number(percentile(r.keypoint_mm, 0.5))
          << ", \"handedness_share\": " << json_number(r.handedness_share())
          << ", \"rotation_error_deg\": {\"median\": " << percentile(r.rot_deg, 0.5)
          << ", \"p95\": " << percentile(r.rot_deg, 0.95) << "}"
          << ", \"translation_error_mm\": {\"median\": " << percentile(r.trans_mm, 0.5)
          << ", \"p95\": " << percentile(r.trans_mm, 0.95) << "}";
      if (!r.object_mm.empty()) {
        out << ", \"object_identified\": " << (r.object_identified ? "true" : "false")
            << ", \"object_translation_error_mm\": {\"median\": " << percentile(r.object_mm, 0.5)
            << ", \"p95\": " << percentile(r.object_mm, 0.95) << "}"
            << ", \"interaction_share\": "
            << (r.touching ? static_cast<double>(r.interaction_chosen) / r.touching : 0.0);
      }
      out << ", \"rmse_mm_median\": " << percentile(r.rmse_mm, 0.5)
          << ", \"fps\": " << 1000.0 * n / r.total << ", \"first_frame_ms\": " << r.first_ms
          << ", \"tracking_frame_ms_median\": " << percentile(r.tracking_ms, 0.5)
          << ", \"stage_ms\": {\"planes\": " << r.planes / n << ", \"clusters\": " << r.clusters / n
          << ", \"matching\": " << r.matching / n << "}}";
    }
    out << "]}\n";
  }
  return 0;
}
