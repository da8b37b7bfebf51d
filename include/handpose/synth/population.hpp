// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// A seeded population of hands other than the standard one: other sizes and proportions, so
// that the synthetic sequences test the fit on hands the templates were not made of.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <handpose/core/random.hpp>
#include <handpose/model/hand_model.hpp>

namespace handpose::synth {

/// How far a population's hands stray from the standard hand (HandDimensions{}): each factor
/// is drawn uniformly in [1 - a, 1 + a] for a spread a, the size in [min_scale, max_scale].
struct PopulationParams {
  double min_scale = 0.85;  ///< the overall size (HandDimensions::scale)
  double max_scale = 1.15;
  double palm = 0.08;     ///< the palm's length and its width, each its own factor
  double fingers = 0.10;  ///< each finger's length and the thumb's, each its own factor
  double radius = 0.10;   ///< the fingers' and the thumb's thickness, one factor

  /// @throws std::invalid_argument naming the field out of its domain
  void validate() const {
    const auto spread = [](double a, const char* name) {
      if (!(a >= 0.0 && a < 0.5))
        throw std::invalid_argument(std::string("PopulationParams: ") + name +
                                    " must be in [0, 0.5)");
    };
    if (!(min_scale > 0.0 && min_scale <= max_scale && max_scale < 10.0))
      throw std::invalid_argument(
          "PopulationParams: min_scale and max_scale must satisfy 0 < min_scale <= max_scale");
    spread(palm, "palm");
    spread(fingers, "fingers");
    spread(radius, "radius");
  }
};

/// Hand `index` of the population drawn from `seed`: the same (seed, index) gives the same
/// hand on every platform.
/// @throws std::invalid_argument for invalid parameters (PopulationParams::validate)
[[nodiscard]] inline HandDimensions population_hand(std::uint64_t seed, std::size_t index,
                                                    const PopulationParams& p = {}) {
  p.validate();
  Rng rng(splitmix64(seed + splitmix64(index)));
  const auto factor = [&](double spread) { return 1.0 - spread + 2.0 * spread * rng.unit(); };
  HandDimensions d;
  d.scale = p.min_scale + (p.max_scale - p.min_scale) * rng.unit();
  d.palm_length *= factor(p.palm);
  d.palm_width *= factor(p.palm);
  for (auto& finger : d.phalanges) {
    const double f = factor(p.fingers);
    for (double& l : finger)
      l *= f;
  }
  const double thumb = factor(p.fingers);
  for (double& l : d.thumb)
    l *= thumb;
  const double r = factor(p.radius);
  for (double& fr : d.finger_radius)
    fr *= r;
  d.thumb_radius *= r;
  return d;
}

}  // namespace handpose::synth
