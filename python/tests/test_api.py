# SPDX-License-Identifier: BSD-3-Clause
# The rest of the module's surface: index subsets, result objects that view the C++ results,
# your own templates in the estimator, the synthetic world, and every new argument's bad input.
import numpy as np
import pytest

import handpose


def blobs(seed=4):
    rng = np.random.default_rng(seed)
    return np.vstack([rng.normal(c, 0.004, (n, 3)) for c, n in (((0, 0, 1), 300), ((0.2, 0, 1), 200), ((0, 0.2, 1), 100))])


def test_a_subset_is_clustered_as_the_points_it_names():
    points = blobs()
    subset = np.arange(0, 600, 2)
    for f in (lambda p, **k: handpose.cluster_dbscan(p, eps=0.02, min_points=4, **k),
              lambda p, **k: handpose.euclidean_clusters(p, tolerance=0.02, **k),
              lambda p, **k: handpose.kmeans(p, k=3, seed=1, **k)):
        np.testing.assert_array_equal(f(points, indices=subset).labels, f(points[subset]).labels)
    removal = handpose.remove_planes(points, indices=subset, max_planes=0)
    np.testing.assert_array_equal(removal.remaining, subset)


def test_results_are_read_only_views_that_outlive_their_object():
    c = handpose.kmeans(blobs(), k=3, seed=2)
    labels, centroids = c.labels, c.centroids
    assert not labels.flags.writeable and not centroids.flags.writeable
    del c
    assert labels.shape == (600,) and sorted(np.bincount(labels)) == [100, 200, 300]
    np.testing.assert_allclose(sorted(centroids[:, 0] + centroids[:, 1]), [0.0, 0.2, 0.2], atol=0.002)
    members = handpose.kmeans(blobs(), k=3, seed=2).members()
    assert [len(m) for m in members] == [300, 200, 100] and list(members[2][:2]) == [500, 501]


def test_your_own_templates_are_matched():
    library = handpose.TemplateSet.builtin(["palm", "fist"])
    mine = handpose.TemplateSet()
    for name in library.names:
        mine.add("my_" + name, library[name].cloud.astype(np.float64), T_camera_model=library[name].T_camera_model)
    assert len(mine) == 2 and "my_palm" in mine and mine["my_fist"].kind == "gesture"
    seq = handpose.synth.make_sequence("static", seed=1, frames=1)
    assert seq.truth(0).gesture == "palm"
    est = handpose.HandPoseEstimator(templates=mine, label="template", left_hands=False)
    r = est.process(seq.render(0).points)
    assert r.track("hand").template == "my_palm"
    assert {c.template for c in r.track("hand").candidates} == {"my_palm", "my_fist"}
    assert abs(sum(c.probability for c in r.track("hand").candidates) - 1) < 1e-12


def test_the_synthetic_world_renders_its_truth():
    seq = handpose.synth.make_sequence("gestures", seed=7, frames=3, hand_scale=0.9)
    assert len(seq) == 3 and seq.name == "gestures" and seq.camera["width"] == 640
    f = seq.render(1)
    assert f.points.shape == (480, 640, 3) and f.points.dtype == np.float32
    assert f.labels.shape == (480, 640) and f.labels.dtype == np.uint8
    hand = f.labels == handpose.synth.label_names.index("hand")
    assert hand.sum() > 500 and np.isfinite(f.points[hand]).all()
    assert np.isnan(f.points[f.labels == 0]).all()
    np.testing.assert_array_equal(f.points, seq.render(1).points)  # the same frame, bit for bit
    truth = seq.truth(1)
    assert truth.keypoints.shape == (21, 3) and truth.handedness == "right"
    wrist = truth.keypoints[0]
    assert np.linalg.norm(f.points[hand].mean(0) - wrist) < 0.15  # the hand is where its truth is
    assert seq.time(1) == pytest.approx(1 / 30)
    with pytest.raises(IndexError):
        seq.render(3)


def test_a_fitted_hand_reports_its_keypoints_and_fingers():
    seq = handpose.synth.make_sequence("static", seed=2, frames=1)
    est = handpose.HandPoseEstimator(left_hands=False)
    est.set_view(**{k: seq.camera[k] for k in ("fx", "fy", "cx", "cy", "width", "height")})
    hand = est.process(seq.render(0).points).track("hand").hand
    assert hand.gesture == "palm" and set(hand.fingers.values()) >= {"extended"}
    assert hand.fit.angles.shape == (len(handpose.dof_names),) and hand.fit.status == "ok"
    err = np.linalg.norm(hand.keypoints - seq.truth(0).keypoints, axis=1)
    assert np.median(err) < 0.02, err
    assert 0 < hand.fit.residuals["data_rms"] < 0.01


@pytest.mark.parametrize(
    "call, error, words",
    [
        (lambda: handpose.stochastic_icp(blobs(), blobs(), restarts=0), ValueError, "restarts"),
        (lambda: handpose.stochastic_icp(blobs(), blobs(), prior=np.eye(3)), ValueError, "prior"),
        (lambda: handpose.kmeans(blobs(), k=0), ValueError, "k must be"),
        (lambda: handpose.euclidean_clusters(blobs(), tolerance=np.nan), ValueError, "tolerance"),
        (lambda: handpose.remove_planes(blobs(), min_share=2.0), ValueError, "min_share"),
        (lambda: handpose.cluster_dbscan(blobs(), indices=[0, 600]), ValueError, "indices: index 600"),
        (lambda: handpose.cluster_dbscan(blobs(), indices=[[0]]), ValueError, "indices: expected a 1-D"),
        (lambda: handpose.kmeans(blobs(), indices=np.array([0.5])), TypeError, "indices: dtype"),
        (lambda: handpose.TemplateSet().add("", blobs()), ValueError, "needs a name"),
        (lambda: handpose.TemplateSet().add("a", np.zeros((0, 3))), ValueError, "has no points"),
        (lambda: handpose.TemplateSet().add("a", np.full((2, 3), np.nan)), ValueError, "non-finite"),
        (lambda: handpose.TemplateSet().add("a", blobs(), kind="tool"), ValueError, "kind"),
        (lambda: handpose.TemplateSet.builtin(["wave"]), ValueError, "wave"),
        (lambda: handpose.TemplateSet.builtin(handedness="both"), ValueError, "handedness"),
        (lambda: handpose.TemplateSet()["palm"], KeyError, "palm"),
        (lambda: handpose.HandPoseEstimator(mode="fast"), ValueError, "mode"),
        (lambda: handpose.HandPoseEstimator(label="best"), ValueError, "label"),
        (lambda: handpose.synth.make_sequence("dance"), ValueError, "dance"),
        (lambda: handpose.synth.make_sequence("static", hand_distance=9.0), ValueError, "hand_distance"),
    ],
)
def test_bad_input_names_the_argument(call, error, words):
    with pytest.raises(error, match=words):
        call()


def test_an_empty_cloud_is_a_status_everywhere():
    empty, some = np.zeros((0, 3)), blobs()
    for r in (handpose.kmeans(empty), handpose.euclidean_clusters(empty), handpose.remove_planes(empty),
              handpose.fit_plane_ransac(empty), handpose.stochastic_icp(empty, some),
              handpose.stochastic_icp(some, empty)):
        assert r.status == "too_few_points", r
    r = handpose.HandPoseEstimator(left_hands=False).process(empty)
    assert r.state == "empty" and r.tracks == []
    assert handpose.voxel_downsample(empty, 0.1).shape == (0, 3)


def test_threads_sharing_an_estimator_take_turns():
    import threading

    cloud = handpose.synth.make_sequence("static", seed=4, frames=1).render(0).points
    est = handpose.HandPoseEstimator(left_hands=False)
    frames, errors = [], []

    def run():
        try:
            for _ in range(3):
                r = est.process(cloud)
                frames.append((r.frame, r.track("hand").template))
        except Exception as e:  # noqa: BLE001  (reported below)
            errors.append(e)

    threads = [threading.Thread(target=run) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert sorted(f for f, _ in frames) == list(range(6)) and {g for _, g in frames} == {"palm"}


def test_a_failed_add_adds_nothing():
    s = handpose.TemplateSet()
    s.add("a", blobs())
    with pytest.raises(ValueError, match="exists"):
        s.add("a", blobs())
    assert s.names == ["a"] and len(s["a"].cloud) == 600


def test_every_call_documents_its_parameters():
    for name in ("icp", "stochastic_icp", "kmeans", "remove_planes", "euclidean_clusters", "depth_to_cloud"):
        doc = getattr(handpose, name).__doc__
        assert name + "(" in doc and "[m]" in doc, name
    assert "tolerance" in handpose.icp.__doc__ and "restarts" in handpose.stochastic_icp.__doc__
    assert "Frame" in handpose.synth.make_sequence.__doc__ or "Sequence" in handpose.synth.make_sequence.__doc__
