#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
# The Python module's overhead over the C++ call, measured in one run on the same data: ICP of
# 3,000 model points onto 15,000 data points (30 iterations, the tree built in the call), and the
# frames after the first of a real ASL depth image through a fresh estimator (that of
# handpose.HandPoseEstimator with left_hands=False): the same searches and tracking frames. The C++ side is python_overhead_ref
# (Google Benchmark); the Python side is timed here. With python3-open3d installed, Open3D's
# registration_icp on the same points is timed too.
#   PYTHONPATH=build/python python3 benchmarks/python_overhead.py \
#       --ref build/benchmarks/python_overhead_ref [--real ../shared/data/real] [--quick]
import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import handpose

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python" / "examples"))
from depth_png import read_depth_mm  # noqa: E402  (the examples' PNG reader)


def surface(n, seed):
    """Points on a bumpy patch about a hand's size, 0.8 m from the camera [m]."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-0.08, 0.08, (n, 2))
    z = 0.8 + 0.02 * np.sin(40 * xy[:, 0]) * np.cos(30 * xy[:, 1])
    return np.column_stack([xy, z]).astype(np.float32)


def per_call(f, repeats, calls):
    """The median over `repeats` of the time of one call [ms], `calls` calls each."""
    f()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            f()
        times.append((time.perf_counter() - start) / calls * 1e3)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ref", required=True, help="build/benchmarks/python_overhead_ref")
    ap.add_argument("--real", default=str(Path(__file__).resolve().parents[2] / "shared" / "data" / "real"))
    ap.add_argument("--quick", action="store_true", help="a smoke run: few repetitions")
    args = ap.parse_args()
    repeats, min_time = (1, "0.01") if args.quick else (5, "0.5")
    calls, frames = (3, 3) if args.quick else (30, 30)

    data = surface(15000, 1)
    c, s = np.cos(0.08), np.sin(0.08)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], np.float32)
    model = (surface(3000, 2) @ R.T + np.float32([0.004, -0.003, 0.002])).astype(np.float32)
    frame_name, fx, fy, cx, cy, max_depth = "a_depth_0_0030.png", 575.8157, 575.8157, 49.0, 61.0, 0.972
    png = Path(args.real) / "asl_kinect_dev" / frame_name

    with tempfile.TemporaryDirectory() as tmp:
        model.tofile(Path(tmp) / "model.bin")
        data.tofile(Path(tmp) / "data.bin")
        out = subprocess.run(
            [args.ref, "--model", str(Path(tmp) / "model.bin"), "--data", str(Path(tmp) / "data.bin"),
             "--depth", str(png), "--intrinsics", f"{fx},{fy},{cx},{cy}", "--max-depth", str(max_depth),
             "--frames", str(frames),
             "--benchmark_format=json", f"--benchmark_min_time={min_time}",
             f"--benchmark_repetitions={repeats}", "--benchmark_report_aggregates_only=true"],
            check=True, capture_output=True, text=True).stdout
    rows = json.loads(out)["benchmarks"]
    cpp = {r["run_name"].split("/")[0]: r["real_time"] for r in rows if r.get("aggregate_name", "median") == "median"}

    py_icp = per_call(lambda: handpose.icp(model, data, max_iterations=30, tolerance=0.0), repeats, calls)
    cloud = handpose.depth_to_cloud(read_depth_mm(png), fx, fy, cx, cy, depth_scale=0.001, max_depth=max_depth)
    times = []
    for _ in range(repeats):  # as Google Benchmark's repetitions: a fresh estimator each
        est = handpose.HandPoseEstimator(gestures=["palm", "gun", "fist"], num_threads=2, seed=1,
                                         left_hands=False)
        est.process(cloud)  # the first frame's search is not timed
        start = time.perf_counter()
        for _ in range(frames):
            est.process(cloud)
        times.append((time.perf_counter() - start) / frames * 1e3)
    py_frame = statistics.median(times)

    print(f"icp 3k -> 15k, 30 iterations: C++ {cpp['icp']:.3f} ms, Python {py_icp:.3f} ms, "
          f"overhead {100 * (py_icp / cpp['icp'] - 1):+.1f}%")
    print(f"frames 2-{frames + 1} of {frame_name}: C++ {cpp['tracking_frame']:.3f} ms, Python {py_frame:.3f} ms, "
          f"overhead {100 * (py_frame / cpp['tracking_frame'] - 1):+.1f}%")
    try:
        import open3d as o3d
    except ImportError:
        print("open3d: not installed (python3-open3d), its registration_icp not timed")
        return
    src, dst = o3d.geometry.PointCloud(), o3d.geometry.PointCloud()
    src.points = o3d.utility.Vector3dVector(model.astype(np.float64))
    dst.points = o3d.utility.Vector3dVector(data.astype(np.float64))
    crit = o3d.pipelines.registration.ICPConvergenceCriteria(relative_fitness=0.0, relative_rmse=0.0,
                                                             max_iteration=30)
    est_p2p = o3d.pipelines.registration.TransformationEstimationPointToPoint()
    o3d_icp = per_call(lambda: o3d.pipelines.registration.registration_icp(
        src, dst, 1e9, np.eye(4), est_p2p, crit), repeats, calls)
    print(f"open3d registration_icp, same points: {o3d_icp:.3f} ms ({o3d_icp / py_icp:.1f}x handpose.icp)")


if __name__ == "__main__":
    main()
