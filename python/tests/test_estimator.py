# SPDX-License-Identifier: BSD-3-Clause
# The whole frame from Python against C++ on the same real frames: the golden real trace
# (tests/golden/golden_real.txt, written by handpose_golden_record from C++) runs each ASL
# development frame through a fresh HandPoseEstimator with the paper's three gestures; the
# Python module, given the same depth images through depth_to_cloud, must give the same state,
# templates and labels, and the same poses, scores and keypoints to 1e-12.
import os
import sys
from pathlib import Path

import numpy as np
import pytest

import handpose

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "examples"))
from depth_png import read_depth_mm  # noqa: E402  (the examples' PNG reader)

REAL = Path(os.environ.get("HANDPOSE_REAL_DATA_DIR", ROOT.parent / "shared" / "data" / "real"))
GOLDEN = ROOT / "tests" / "golden" / "golden_real.txt"


def manifest():
    lines = (REAL / "asl_kinect_dev" / "manifest.tsv").read_text().splitlines()
    out = []
    for line in lines:
        if line.startswith("#") or not line.strip():
            continue
        name, _, scale, k, max_depth = line.split("\t")[:5]
        out.append((name, float(scale), [float(v) for v in k.split(",")], float(max_depth)))
    return out


def golden():
    return {l.split()[0]: l.split() for l in GOLDEN.read_text().splitlines() if l.startswith("asl_")}


@pytest.fixture(scope="module")
def estimator_args():
    return dict(gestures=["palm", "gun", "fist"], num_threads=2, seed=1, left_hands=False)


@pytest.mark.parametrize("entry", manifest()[::10], ids=lambda e: e[0])
def test_a_real_frame_is_the_cpp_golden_trace(entry, estimator_args):
    name, scale, (fx, fy, cx, cy), max_depth = entry
    want = golden()["asl_" + name]
    depth = read_depth_mm(REAL / "asl_kinect_dev" / name)
    cloud = handpose.depth_to_cloud(depth, fx, fy, cx, cy, depth_scale=scale, max_depth=max_depth)
    assert cloud.shape == depth.shape + (3,) and cloud.dtype == np.float32
    r = handpose.HandPoseEstimator(**estimator_args).process(cloud)
    got = [r.state, str(len(r.tracks))]
    numbers_got, numbers_want = [], []
    tokens = iter(want[3:])
    assert [next(tokens), next(tokens)] == got
    for t in r.tracks:
        assert [next(tokens), next(tokens)] == [t.role, t.matched_template]
        numbers_got += list(t.T_camera_model[:3].ravel()) + [t.rmse, t.score]
        numbers_want += [float(next(tokens)) for _ in range(14)]
        if t.hand is None:
            assert next(tokens) == "-"
            continue
        h = t.hand
        assert [next(tokens), next(tokens), next(tokens)] == [t.template, h.gesture, h.handedness]
        numbers_got += [h.scale]
        numbers_want += [float(next(tokens)), float(next(tokens))][:1]  # the energy is not bound
        numbers_got += list(h.keypoints[[0, 4, 8]].ravel())
        numbers_want += [float(next(tokens)) for _ in range(9)]
    assert next(tokens, None) is None
    np.testing.assert_allclose(numbers_got, numbers_want, rtol=0, atol=1e-12)


def test_depth_to_cloud_is_the_pinhole():
    depth = np.array([[0, 1000], [2000, 70000 % 65536]], dtype=np.uint16)
    c = handpose.depth_to_cloud(depth, 500.0, 400.0, 0.5, 0.25, depth_scale=0.001, max_depth=3.0)
    assert np.isnan(c[0, 0]).all() and np.isnan(c[1, 1]).all()  # no depth; past max_depth
    np.testing.assert_allclose(c[0, 1], [(1 - 0.5) * 1.0 / 500, (0 - 0.25) * 1.0 / 400, 1.0], rtol=1e-6)
    np.testing.assert_allclose(c[1, 0], [(0 - 0.5) * 2.0 / 500, (1 - 0.25) * 2.0 / 400, 2.0], rtol=1e-6)
    with pytest.raises(ValueError, match="depth: expected shape"):
        handpose.depth_to_cloud(np.zeros(4, np.uint16), 1, 1, 0, 0)
    with pytest.raises(ValueError, match="fx, fy"):
        handpose.depth_to_cloud(depth, np.nan, 1, 0, 0)
    with pytest.raises(TypeError, match="depth: dtype"):
        handpose.depth_to_cloud(depth.astype(np.int8), 1, 1, 0, 0)
