# SPDX-License-Identifier: BSD-3-Clause
"""handpose from Python, start to end: a synthetic sequence tracked frame by frame against its
truth, then a real Kinect frame (the NYU hand dataset's test frame 1) as a fresh start; the
cloud, the matched template and the RMSE over time plotted with matplotlib when it is there.

    PYTHONPATH=build/python python3 python/examples/walkthrough.py [--frames 60]
        [--real ../shared/data/real] [--plots DIR]
"""
import argparse
import sys
from pathlib import Path

import numpy as np

import handpose

sys.path.insert(0, str(Path(__file__).resolve().parent))
from depth_png import read_depth_mm  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--frames", type=int, default=0, help="0: the sequence's own length")
parser.add_argument("--real", type=Path, default=ROOT.parent / "shared" / "data" / "real")
parser.add_argument("--plots", type=Path, default=Path("walkthrough_plots"))
args = parser.parse_args()

# The synthetic sequence: 'gestures' walks through every named pose, each held and turned.
seq = handpose.synth.make_sequence("gestures", seed=1, frames=args.frames)
est = handpose.HandPoseEstimator(gestures=handpose.synth.gesture_names(), num_threads=2, seed=1)
est.set_view(**seq.camera)
rows = []
for i in range(len(seq)):
    frame, truth = seq.render(i), seq.truth(i)
    r = est.process(frame.points, stamp=seq.time(i))
    hand = r.track("hand")
    rows.append((i, r.state, hand.template if hand else "-", truth.gesture, hand.rmse if hand else np.nan,
                 np.median(np.linalg.norm(hand.hand.keypoints - truth.keypoints, axis=1)) if hand and hand.hand else np.nan,
                 r.timings_ms["total"]))
right = sum(row[2] == row[3] for row in rows)
print(f"synthetic 'gestures', {len(rows)} frames: {right} right ({100 * right / len(rows):.1f}%), "
      f"median keypoint error {1000 * np.nanmedian([row[5] for row in rows]):.1f} mm, "
      f"median frame {np.median([row[6] for row in rows]):.1f} ms")
for row in rows[:: max(1, len(rows) // 6)]:
    print(f"  frame {row[0]:3d} {row[1]:10s} {row[2]:6s} (truth {row[3]:6s}) rmse {1000 * row[4]:.2f} mm")

# A real frame: NYU test frame 1, an open palm 0.8 m away; 2001 mm is NYU's far clip.
nyu = args.real / "nyu_hand" / "depth_1_0000001.png"
depth = read_depth_mm(nyu, encoding="nyu")
cloud = handpose.depth_to_cloud(depth, 588.036865, 587.075073, 320, 240, depth_scale=0.001, max_depth=2.0)
real = handpose.HandPoseEstimator(num_threads=2, seed=1, planes=False)
real.set_view(588.036865, 587.075073, 320, 240, depth.shape[1], depth.shape[0])
r = real.process(cloud)
hand = r.track("hand")
print(f"NYU frame 1: state {r.state}, {r.cluster_count} clusters, hand "
      + (f"'{hand.template}' (template '{hand.matched_template}', rmse {1000 * hand.rmse:.2f} mm)" if hand else "none"))
if hand and hand.hand:
    print(f"  fitted {hand.hand.handedness} hand, scale {hand.hand.scale:.3f}, fingers {hand.hand.fingers}")
    print(f"  probabilities: " + ", ".join(f"{c.template} {c.probability:.2f}" for c in hand.candidates))

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed (apt-get install python3-matplotlib): no plots")
    sys.exit(0)

args.plots.mkdir(parents=True, exist_ok=True)
fig, ax = plt.subplots(figsize=(7, 3))
ax.plot([row[0] for row in rows], [1000 * row[4] for row in rows])
ax.set_xlabel("frame")
ax.set_ylabel("RMSE [mm]")
ax.set_title("'gestures': the chosen template's RMSE")
fig.tight_layout()
fig.savefig(args.plots / "rmse.png")

fig = plt.figure(figsize=(6, 6))
ax = fig.add_subplot(projection="3d")
points = cloud.reshape(-1, 3)
points = points[np.isfinite(points).all(1)][::4]
ax.scatter(points[:, 0], points[:, 2], -points[:, 1], s=0.3, c="grey")
if hand:
    template = handpose.TemplateSet.builtin([hand.matched_template])[hand.matched_template].cloud
    T = hand.T_camera_model
    placed = template @ T[:3, :3].T + T[:3, 3]
    ax.scatter(placed[:, 0], placed[:, 2], -placed[:, 1], s=0.5, c="tab:red", label=hand.matched_template)
    ax.legend()
ax.set_title("NYU frame 1: the cloud and the matched template")
fig.savefig(args.plots / "nyu.png")
print(f"plots: {args.plots / 'rmse.png'}, {args.plots / 'nyu.png'}")
