# SPDX-License-Identifier: BSD-3-Clause
# The Python module against NumPy's own answers on the same data: the nearest neighbours by
# brute force, a known rigid motion recovered, clusters that are apart; the arrays read in
# place; bad input raising ValueError or TypeError naming the argument; the GIL released.
import threading
import time

import numpy as np
import pytest

import handpose


def cloud(n, seed=1, dtype=np.float64):
    return np.random.default_rng(seed).uniform(-0.2, 0.2, (n, 3)).astype(dtype)


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def pose(R, t):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def brute_nearest(points, queries):
    d2 = ((queries[:, None, :].astype(float) - points[None, :, :].astype(float)) ** 2).sum(-1)
    return d2.argmin(1), d2.min(1)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_kdtree_nearest_is_the_brute_force_answer(dtype):
    points, queries = cloud(2000, 1, dtype), cloud(300, 2, dtype)
    index, d2 = handpose.KdTree(points).nearest(queries)
    want_index, want_d2 = brute_nearest(points, queries)
    assert index.dtype == np.int64 and d2.dtype == np.float64
    np.testing.assert_array_equal(index, want_index)
    np.testing.assert_allclose(d2, want_d2, rtol=1e-12, atol=0)


def test_kdtree_knn_and_radius_are_the_brute_force_answer():
    points, queries = cloud(1500, 8), cloud(40, 9)
    tree = handpose.KdTree(points)
    index, d2 = tree.knn(queries, 7)
    full = ((queries[:, None, :] - points[None, :, :]) ** 2).sum(-1)
    order = np.lexsort((np.broadcast_to(np.arange(1500), full.shape), full), axis=1)[:, :7]
    np.testing.assert_array_equal(index, order)
    np.testing.assert_allclose(d2, np.take_along_axis(full, order, 1), rtol=1e-12, atol=0)
    few, few_d2 = handpose.KdTree(points[:3]).knn(queries[:1], 5)
    assert list(few[0, 3:]) == [-1, -1] and list(few_d2[0, 3:]) == [np.inf, np.inf]
    within, w_d2 = tree.radius(queries[0], 0.05)
    want = np.flatnonzero(full[0] <= 0.05**2)
    want = want[np.argsort(full[0, want], kind="stable")]
    np.testing.assert_array_equal(within, want)
    assert np.all(np.diff(w_d2) >= 0)


def test_kdtree_max_distance_and_holes():
    points = cloud(500)
    points[7] = np.nan  # a depth hole: never indexed, never returned
    tree = handpose.KdTree(points)
    assert tree.indexed_count == 499
    index, d2 = tree.nearest(np.array([[5.0, 5.0, 5.0], points[3], [np.nan, 0, 0]]), 0.1)
    assert list(index) == [-1, 3, -1]
    assert d2[0] == np.inf and d2[1] == 0.0 and d2[2] == np.inf


def test_kdtree_reads_the_array_in_place():
    # The index is built at the first query; the distances are read from the array itself.
    points = cloud(100)
    tree = handpose.KdTree(points)
    points += 1.0
    _, d2 = tree.nearest(points[:1])
    assert d2[0] == 0.0


def test_strided_and_fortran_arrays_give_the_same_answer():
    big, queries = cloud(4000), cloud(50, 3)
    rows = big[::2]  # a step between rows: read in place
    assert not rows.flags.c_contiguous
    fortran = np.asfortranarray(rows)  # coordinates apart: copied
    want = handpose.KdTree(np.ascontiguousarray(rows)).nearest(queries)
    for a in (rows, fortran):
        got = handpose.KdTree(a).nearest(queries)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])


def test_estimate_rigid_recovers_a_known_motion():
    source = cloud(400)
    T = pose(rotation([1, 2, 3], 0.7), [0.1, -0.2, 0.3])
    target = source @ T[:3, :3].T + T[:3, 3]
    fit = handpose.estimate_rigid(source, target)
    assert fit.status == "ok"
    np.testing.assert_allclose(fit.T_target_source, T, rtol=0, atol=1e-12)
    assert fit.rmse < 1e-12 and fit.used_pairs == 400
    scaled = handpose.estimate_rigid(source, 1.5 * target, scaling=True)
    assert scaled.scale == pytest.approx(1.5, abs=1e-12)


def test_icp_converges_to_a_small_motion():
    data = cloud(3000)
    T = pose(rotation([0, 0, 1], 0.05), [0.01, 0.0, -0.005])
    model = (data[::3] - T[:3, 3]) @ T[:3, :3]  # data = T model
    r = handpose.icp(model, data, max_iterations=100, tolerance=1e-12, motion_tolerance=1e-12)
    assert r.status == "ok" and r.converged
    np.testing.assert_allclose(r.T_target_source, T, atol=1e-7)  # ICP stops on its motion
    assert r.rmse < 1e-7 and r.fitness == 1.0
    # The same through a tree built once, and from an initial pose.
    again = handpose.icp(model, handpose.KdTree(data), initial=T, max_iterations=5)
    np.testing.assert_allclose(again.T_target_source, T, atol=1e-7)


def test_cluster_dbscan_separates_blobs():
    rng = np.random.default_rng(4)
    blobs = [rng.normal(c, 0.005, (n, 3)) for c, n in (((0, 0, 1), 300), ((0.3, 0, 1), 200))]
    points = np.vstack(blobs + [[[np.nan, 0, 0]]])
    c = handpose.cluster_dbscan(points, eps=0.02, min_points=5)
    labels = c.labels
    assert labels.dtype == np.int32 and labels.shape == (501,)
    assert c.status == "ok" and c.cluster_count == 2
    assert set(labels[:300]) == {0} and set(labels[300:500]) == {1} and labels[500] == -1


def test_fit_plane_ransac_finds_the_wall():
    rng = np.random.default_rng(7)
    wall = np.column_stack([rng.uniform(-1, 1, 800), rng.uniform(-1, 1, 800), np.full(800, 2.0)])
    wall[:, 2] += rng.normal(0, 0.002, 800)
    hand = rng.normal((0, 0, 1.2), 0.03, (200, 3))
    f = handpose.fit_plane_ransac(np.vstack([wall, hand]), distance_threshold=0.01, seed=3)
    assert f.status == "ok"
    normal, d = f.plane[:3], f.plane[3]
    assert abs(abs(normal[2]) - 1) < 1e-3 and abs(abs(d) - 2.0) < 1e-2
    inliers = set(f.inliers.tolist())
    assert len(inliers & set(range(800))) >= 790 and not inliers & set(range(800, 1000))


def test_voxel_downsample_keeps_a_centroid_per_cube():
    points = np.array([[0.01, 0.01, 0.01], [0.03, 0.03, 0.03], [0.51, 0.5, 0.5], [np.nan] * 3])
    out = handpose.voxel_downsample(points, 0.1)
    assert out.dtype == np.float32 and out.shape == (2, 3)
    got = out[np.argsort(out[:, 0])]
    np.testing.assert_allclose(got, [[0.02, 0.02, 0.02], [0.51, 0.5, 0.5]], rtol=1e-6)


@pytest.mark.parametrize(
    "call, error, words",
    [
        (lambda: handpose.KdTree(np.zeros((5, 2))), ValueError, "points: expected shape (N, 3)"),
        (lambda: handpose.KdTree(np.zeros((5, 3), np.int32)), TypeError, "points: dtype"),
        (lambda: handpose.KdTree([[0, 0, 0]]), TypeError, "points: expected a NumPy array"),
        (lambda: handpose.KdTree(cloud(5)).nearest(np.zeros(3)), ValueError, "queries"),
        (lambda: handpose.KdTree(cloud(5)).knn(cloud(2), 0), ValueError, "k: must be >= 1"),
        (lambda: handpose.KdTree(cloud(5)).radius(np.zeros(2), 0.1), ValueError, "query"),
        (lambda: handpose.KdTree(cloud(5)).radius(np.zeros(3), -1.0), ValueError, "radius"),
        (lambda: handpose.estimate_rigid(cloud(5), cloud(6)), ValueError, "same size"),
        (lambda: handpose.icp(cloud(5), cloud(5), initial=np.eye(3)), ValueError, "initial"),
        (lambda: handpose.icp(cloud(5), cloud(5), max_iterations=-1), ValueError, "max_iterations"),
        (lambda: handpose.cluster_dbscan(cloud(5), eps=np.nan), ValueError, "eps"),
        (lambda: handpose.cluster_dbscan(cloud(5), min_points=0), ValueError, "min_points"),
        (lambda: handpose.fit_plane_ransac(cloud(5), distance_threshold=-1), ValueError, "distance_threshold"),
        (lambda: handpose.voxel_downsample(cloud(5), 0.0), ValueError, "leaf"),
    ],
)
def test_bad_input_names_the_argument(call, error, words):
    with pytest.raises(error, match=words.replace("(", r"\(").replace(")", r"\)")):
        call()


def test_an_empty_cloud_is_a_status_not_an_error():
    empty = np.zeros((0, 3))
    assert handpose.cluster_dbscan(empty).status == "too_few_points"
    assert handpose.estimate_rigid(empty, empty).status == "too_few_points"
    assert handpose.icp(empty, cloud(10)).status == "too_few_points"
    index, d2 = handpose.KdTree(empty).nearest(cloud(2))
    assert list(index) == [-1, -1] and list(d2) == [np.inf, np.inf]


def test_icp_releases_the_gil():
    data = cloud(15000, 5)
    model = cloud(3000, 6) * 0.9
    tree = handpose.KdTree(data)
    def run():
        for _ in range(10):
            handpose.icp(model, tree, max_iterations=30, tolerance=0, motion_tolerance=0)

    run()

    def wall(threads):
        best = np.inf
        for _ in range(3):
            ts = [threading.Thread(target=run) for _ in range(threads)]
            start = time.perf_counter()
            for t in ts:
                t.start()
            for t in ts:
                t.join()
            best = min(best, time.perf_counter() - start)
        return best

    one, two = wall(1), wall(2)
    print(f"icp 3k -> 15k, 10 calls: one thread {one:.3f} s, two threads {two:.3f} s")
    assert two < 1.6 * one, f"two threads took {two:.3f} s, one {one:.3f} s"
