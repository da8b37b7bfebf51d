// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
//
// Built with -march=native, as many users build (with AVX, Eigen wants 32-byte alignment for a
// Vector4d and its kin): the plain operator new here returns memory 16 bytes past a 32-byte
// boundary, which the standard allows for new without an alignment argument, so code that
// keeps an over-aligned Eigen value in storage from plain new (std::stable_sort's buffer did, in
// plane_ransac) faults at once instead of when the heap happens to misalign it. The aligned
// forms of new are left as they are. Four frames of `static` through HandPoseEstimator: the
// palm on each.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <new>

#include <handpose/matching.hpp>
#include <handpose/synth.hpp>

namespace {
void* misaligned(std::size_t n) {
  auto* p = static_cast<unsigned char*>(std::aligned_alloc(32, ((n + 16 + 31) / 32) * 32));
  return p == nullptr ? nullptr : p + 16;
}
void release(void* p) {
  if (p != nullptr)
    std::free(reinterpret_cast<void*>(reinterpret_cast<std::uintptr_t>(p) - 16));
}
}  // namespace

void* operator new(std::size_t n) {
  if (void* p = misaligned(n))
    return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  return operator new(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return misaligned(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return misaligned(n);
}
void operator delete(void* p) noexcept {
  release(p);
}
void operator delete[](void* p) noexcept {
  release(p);
}
void operator delete(void* p, std::size_t) noexcept {
  release(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  release(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  release(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  release(p);
}

int main() {
  namespace hs = handpose::synth;
  handpose::TemplateSet templates;
  const auto all = hs::make_templates({.max_points = 400});
  for (const char* n : {"palm", "gun", "fist"})
    templates.add(all.at(n));
  const auto seq = hs::make_sequence("static", {.seed = 1});
  handpose::EstimatorParams p;
  p.matcher.mode = handpose::MatchMode::gestures;
  p.matcher.seed = 1;
  handpose::HandPoseEstimator est(templates, p);
  int palms = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& r = est.process(seq.render(i).points);
    const handpose::Track* hand = r.track("hand");
    palms += hand != nullptr && hand->template_name == "palm" ? 1 : 0;
  }
  std::printf("palm in %d of 4 frames\n", palms);
  return palms == 4 ? 0 : 1;
}
