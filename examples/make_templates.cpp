// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// make_templates: writes the built-in template set (gestures, objects, interactions) as PLY,
// one file per template in its own frame, so users can look at them or replace them with
// scans of their own (TemplateSet::add takes any cloud).
//
//   make_templates [DIR] [--distance M]
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <handpose/synth.hpp>

#include "io/ply.hpp"

int main(int argc, char** argv) {
  std::string dir = "templates";
  handpose::synth::TemplateParams tp;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--distance" && i + 1 < argc)
      tp.distance = std::atof(argv[++i]);
    else if (a.rfind("--", 0) == 0) {
      std::fprintf(stderr, "usage: make_templates [DIR] [--distance M]\n");
      return 2;
    } else
      dir = a;
  }
  try {
    std::filesystem::create_directories(dir);
    const auto set = handpose::synth::make_templates(tp);
    for (const auto& t : set.templates) {
      const std::string path = (std::filesystem::path(dir) / (t.name + ".ply")).string();
      handpose::io::write_ply(path, t.cloud);
      const char* kind = t.kind == handpose::TemplateKind::gesture  ? "gesture"
                         : t.kind == handpose::TemplateKind::object ? "object"
                                                                    : "interaction";
      std::printf("%-13s %-11s %5zu points  %s\n", t.name.c_str(), kind, t.cloud.size(),
                  path.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_templates: %s\n", e.what());
    return 1;
  }
  return 0;
}
