// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// Hysteresis on the gesture label.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <stdexcept>

namespace handpose {

/// Hysteresis on the gesture label (LabelHysteresis): another template takes over when its
/// relative lead over the current one, summed over the frames (a frame behind subtracts),
/// reaches margin x frames: in one frame on a clear change, in `frames` frames at a lead of
/// `margin`, later on a smaller steady lead.
struct LabelParams {
  bool enabled = true;  ///< false: each frame's best score names the label
  double margin = 0.08;  ///< a relative lead (1 - score / current score) a frame ...
  int frames = 2;        ///< ... held over this many frames switches the label

  /// @throws std::invalid_argument naming the field out of its domain
  void validate() const {
    if (!(margin >= 0.0) || frames < 1)
      throw std::invalid_argument("LabelParams: margin must be >= 0, frames >= 1");
  }
};

/// Hysteresis on a label chosen frame by frame by the lowest score (PoseMatcher's gesture
/// label). The best other label gathers evidence against the current one: each frame its
/// relative lead, 1 - its score / the current's (negative while it is behind; the sum is kept
/// at 0 or above). It takes over once the sum reaches margin x frames: at once on a clear
/// change (the old template fits 30-40% worse on a gesture change's first frame), in `frames`
/// frames at a lead of `margin`, and later on a small lead held over many frames, where a
/// per-frame bound would keep whichever label came first for good; a lead that comes and goes
/// does not switch (two templates that fit the data equally well keep the current label).
class LabelHysteresis {
 public:
  static constexpr std::size_t none = std::numeric_limits<std::size_t>::max();

  /// Forgets the challenger (a new track, or a new current label from elsewhere).
  void reset() noexcept {
    challenger_ = none;
    evidence_ = 0.0;
  }

  /// The label to report this frame, given the current one and each label's score (a
  /// non-finite score: that label failed). `current` out of range: the best is returned.
  /// @throws std::invalid_argument for a margin < 0 or frames < 1
  [[nodiscard]] std::size_t update(std::size_t current, std::span<const double> scores,
                                   double margin, int frames) {
    if (!(margin >= 0.0) || frames < 1)
      throw std::invalid_argument("LabelHysteresis: margin must be >= 0, frames >= 1");
    std::size_t best = 0;
    for (std::size_t i = 1; i < scores.size(); ++i) {
      if (scores[i] < scores[best])
        best = i;
    }
    if (current >= scores.size() || !std::isfinite(scores[current])) {
      reset();
      return best;  // no current label, or it failed outright
    }
    if (best != current && best != challenger_) {
      reset();  // a new challenger starts afresh
      challenger_ = best;
    }
    if (challenger_ >= scores.size() || challenger_ == current)
      return current;
    const double lead =
        std::isfinite(scores[challenger_]) ? 1.0 - scores[challenger_] / scores[current] : -1.0;
    evidence_ = std::max(0.0, evidence_ + lead);
    if (evidence_ >= margin * frames) {
      const std::size_t next = challenger_;
      reset();
      return next;
    }
    return current;
  }

 private:
  std::size_t challenger_ = none;
  double evidence_ = 0.0;
};

}  // namespace handpose
