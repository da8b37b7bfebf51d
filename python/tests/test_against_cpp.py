# SPDX-License-Identifier: BSD-3-Clause
# Every binding against the C++ library on the same data: python_reference (tests/reference.cpp,
# built beside the module) makes the same call in C++ and prints its result to 17 digits. The
# data is a rendered Kinect v1 frame of the synthetic world: its hand, its wall, all of it.
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import handpose


def reference_program():
    path = os.environ.get("HANDPOSE_PYTHON_REFERENCE") or Path(handpose.__file__).parent / "python_reference"
    assert Path(path).is_file(), f"{path}: the C++ reference is not built (target python_reference)"
    return str(path)


def cpp(function, *clouds, tmp, **params):
    files = []
    for k, c in enumerate(clouds):
        files.append(tmp / f"{function}_{k}.bin")
        np.ascontiguousarray(c, dtype="<f4").tofile(files[-1])
    args = [f"{k}={','.join(map(repr, np.ravel(v)))}" if np.ndim(v) else f"{k}={v!r}" for k, v in params.items()]
    out = subprocess.run([reference_program(), function, *map(str, files), *args],
                         check=True, capture_output=True, text=True).stdout
    fields = {}
    for line in out.splitlines():
        name, *values = line.split()
        fields[name] = values[0] if name == "status" else np.array(values, dtype=float)
    return fields


@pytest.fixture(scope="module")
def frame():
    seq = handpose.synth.make_sequence("gestures", seed=3, frames=1)
    return seq.render(0)


@pytest.fixture(scope="module")
def scene(frame):
    """Every finite point of the frame, every second row and column (float32, (N, 3))."""
    points = frame.points[::2, ::2].reshape(-1, 3)
    return np.ascontiguousarray(points[np.isfinite(points).all(1)])


@pytest.fixture(scope="module")
def hand(frame):
    return np.ascontiguousarray(frame.points[frame.labels == handpose.synth.label_names.index("hand")])


@pytest.fixture(scope="module")
def palm():
    return handpose.TemplateSet.builtin(["palm"])["palm"].cloud


def assert_pose(got, want):
    np.testing.assert_allclose(got, want.reshape(4, 4), rtol=0, atol=1e-12)


def assert_icp(got, want):
    assert got.status == want["status"]
    assert_pose(got.T_target_source, want["T_target_source"])
    assert got.rmse == pytest.approx(want["rmse"][0], rel=0, abs=1e-12)
    assert got.fitness == pytest.approx(want["fitness"][0], rel=0, abs=1e-12)
    assert [got.iterations, got.converged, got.correspondences, got.best_restart] == list(
        want["iterations"]) + [bool(want["converged"][0])] + list(want["correspondences"]) + list(want["best_restart"])


def assert_clustering(got, want):
    assert got.status == want["status"]
    np.testing.assert_array_equal(got.labels, want["labels"])
    assert got.cluster_count == want["cluster_count"][0]
    np.testing.assert_array_equal(got.sizes, want["sizes"])
    np.testing.assert_allclose(got.centroids.ravel(), want["centroids"], rtol=0, atol=1e-12)
    assert got.iterations == want["iterations"][0]


def test_estimate_rigid(hand, tmp_path):
    target = hand @ np.array([[0.8, -0.6, 0], [0.6, 0.8, 0], [0, 0, 1]], np.float32).T + np.float32(0.1)
    for scaling in (False, True):
        got = handpose.estimate_rigid(hand, target * np.float32(1.2 if scaling else 1), scaling=scaling)
        want = cpp("estimate_rigid", hand, target * np.float32(1.2 if scaling else 1), tmp=tmp_path, scaling=int(scaling))
        assert_pose(got.T_target_source, want["T_target_source"])
        assert [got.scale, got.rmse, got.used_pairs] == pytest.approx([want["scale"][0], want["rmse"][0], want["used_pairs"][0]], rel=0, abs=1e-12)


def test_icp_of_the_palm_onto_the_hand(palm, hand, tmp_path):
    T0 = np.eye(4)
    T0[:3, 3] = hand.mean(0) - palm.mean(0)
    params = dict(max_iterations=40, tolerance=1e-7, max_correspondence_distance=0.05, trim_fraction=0.1)
    for acceleration in (False, True):
        got = handpose.icp(palm, hand, initial=T0, acceleration=acceleration, num_threads=2, **params)
        want = cpp("icp", palm, hand, tmp=tmp_path, initial=T0, acceleration=int(acceleration), num_threads=2, **params)
        assert_icp(got, want)


def test_stochastic_icp_with_and_without_a_prior(palm, hand, tmp_path):
    params = dict(restarts=20, seed=5, num_threads=2)
    assert_icp(handpose.stochastic_icp(palm, hand, **params), cpp("stochastic_icp", palm, hand, tmp=tmp_path, **params))
    prior = np.eye(4)
    prior[:3, 3] = hand.mean(0)
    got = handpose.stochastic_icp(palm, handpose.KdTree(hand), prior=prior, max_rotation=0.5, **params)
    want = cpp("stochastic_icp", palm, hand, tmp=tmp_path, prior=prior, max_rotation=0.5, **params)
    assert_icp(got, want)


def test_knn(scene, hand, tmp_path):
    index, d2 = handpose.KdTree(scene).knn(hand[::7], 5)
    want = cpp("knn", scene, hand[::7], tmp=tmp_path, k=5)
    np.testing.assert_array_equal(index.ravel(), want["indices"])
    np.testing.assert_allclose(d2.ravel(), want["squared_distances"], rtol=0, atol=1e-15)


def test_fit_plane_ransac_finds_the_same_wall(scene, tmp_path):
    params = dict(distance_threshold=0.015, seed=9, num_threads=2)
    got = handpose.fit_plane_ransac(scene, **params)
    want = cpp("fit_plane_ransac", scene, tmp=tmp_path, **params)
    np.testing.assert_allclose(got.plane, want["plane"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(got.inliers, want["inliers"])
    assert [got.iterations, got.rms_distance] == pytest.approx([want["iterations"][0], want["rms_distance"][0]], rel=0, abs=1e-12)
    assert got.status == "ok" and len(got.inliers) > len(scene) // 2


def test_remove_planes_leaves_the_same_points(scene, tmp_path):
    params = dict(distance_threshold=0.015, min_inliers=2000, min_share=0.02, min_extent=0.4, seed=2)
    got = handpose.remove_planes(scene, **params)
    want = cpp("remove_planes", scene, tmp=tmp_path, **params)
    np.testing.assert_array_equal(got.remaining, want["remaining"])
    assert len(got.planes) == want["planes"][0] >= 1
    for k, p in enumerate(got.planes):
        np.testing.assert_allclose(p.plane, want[f"plane{k}_plane"], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(p.inliers, want[f"plane{k}_inliers"])


def test_the_three_clusterings(scene, tmp_path):
    near = scene[scene[:, 2] < 1.95]  # what the wall leaves: hand and arm
    assert_clustering(handpose.cluster_dbscan(near, eps=0.015, min_points=8, num_threads=2),
                      cpp("cluster_dbscan", near, tmp=tmp_path, eps=0.015, min_points=8, num_threads=2))
    assert_clustering(handpose.euclidean_clusters(near, tolerance=0.01, min_cluster_size=20),
                      cpp("euclidean_clusters", near, tmp=tmp_path, tolerance=0.01, min_cluster_size=20))
    got = handpose.kmeans(near, k=4, seed=11, num_threads=2)
    assert_clustering(got, cpp("kmeans", near, tmp=tmp_path, k=4, seed=11, num_threads=2))
    assert got.cluster_count == 4 and got.status == "ok"


def test_voxel_downsample(scene, tmp_path):
    got = handpose.voxel_downsample(scene, 0.02)
    want = cpp("voxel_downsample", scene, tmp=tmp_path, leaf=0.02)
    np.testing.assert_array_equal(got.ravel().astype(float), want["points"])


def made_by_cpp(*args):
    subprocess.run([reference_program(), *map(str, args)], check=True, capture_output=True)


@pytest.mark.parametrize("name", ["palm", "gun", "hand_ball", "bottle"])
def test_the_builtin_templates_are_the_cpp_ones(name, tmp_path):
    made_by_cpp("template", name, tmp_path / "t.bin")
    want = np.fromfile(tmp_path / "t.bin", dtype="<f4").reshape(-1, 3)
    got = handpose.TemplateSet.builtin()[name].cloud
    assert len(got) > 500
    np.testing.assert_array_equal(got, want)


def test_a_rendered_frame_is_the_cpp_one(frame, tmp_path):
    made_by_cpp("render", "gestures", tmp_path / "f", "seed=3", "frames=1", "i=0")
    points = np.fromfile(tmp_path / "f.points", dtype="<f4").reshape(480, 640, 3)
    labels = np.fromfile(tmp_path / "f.labels", dtype=np.uint8).reshape(480, 640)
    np.testing.assert_array_equal(frame.points, points)  # NaN where NaN
    np.testing.assert_array_equal(frame.labels, labels)
    assert (labels == handpose.synth.label_names.index("hand")).sum() > 500


@pytest.mark.parametrize("real, encoding, k, max_depth", [
    ("asl_kinect_dev/a_depth_0_0030.png", "u16", (575.8157, 575.8157, 50, 60), 1.5),
    ("nyu_hand/depth_1_0000001.png", "nyu", (588.036865, 587.075073, 320, 240), 2.0),
])
def test_depth_to_cloud_is_the_examples_reader(real, encoding, k, max_depth, tmp_path):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    from depth_png import read_depth_mm

    path = Path(os.environ.get("HANDPOSE_REAL_DATA_DIR", Path(__file__).resolve().parents[3] / "shared" / "data" / "real")) / real
    fx, fy, cx, cy = k
    made_by_cpp("depth_to_cloud", path, tmp_path / "c.bin", f"fx={fx}", f"fy={fy}", f"cx={cx}", f"cy={cy}",
                f"max_depth={max_depth}", f"nyu={int(encoding == 'nyu')}")
    depth = read_depth_mm(path, encoding)
    got = handpose.depth_to_cloud(depth, fx, fy, cx, cy, depth_scale=0.001, max_depth=max_depth)
    want = np.fromfile(tmp_path / "c.bin", dtype="<f4").reshape(got.shape)
    np.testing.assert_array_equal(got, want)
    assert np.isfinite(got).all(2).sum() > 1000
