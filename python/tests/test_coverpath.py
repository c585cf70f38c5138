"""pytest suite of the Python bindings (run by `make test` through CTest).

Each test asserts a property that could fail. Meshes are generated here.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import coverpath


def icosphere(subdivisions, radius):
    """An icosphere as (V, F), built here so that the tests need no file."""
    t = (1.0 + 5.0 ** 0.5) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
         (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
         (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    v = [np.array(p, dtype=float) / np.linalg.norm(p) for p in v]
    for _ in range(subdivisions):
        middle = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in middle:
                p = v[a] + v[b]
                v.append(p / np.linalg.norm(p))
                middle[key] = len(v) - 1
            return middle[key]

        f = [tri for a, b, c in f for tri in
             ((a, mid(a, b), mid(c, a)), (b, mid(b, c), mid(a, b)), (c, mid(c, a), mid(b, c)),
              (mid(a, b), mid(b, c), mid(c, a)))]
    return np.array(v) * radius, np.array(f, dtype=np.int32)


def write_ply(path, V, F):
    with open(path, "w") as out:
        out.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty double x\nproperty double y\n"
                  "property double z\nelement face %d\nproperty list uchar int vertex_indices\nend_header\n"
                  % (len(V), len(F)))
        for p in V:
            out.write("%.17g %.17g %.17g\n" % tuple(p))
        for t in F:
            out.write("3 %d %d %d\n" % tuple(t))


@pytest.fixture
def ball(tmp_path):
    V, F = icosphere(3, 0.03)
    path = tmp_path / "ball.ply"
    write_ply(path, V, F)
    return path, V, F


def test_arrays_round_trip_and_views_copy_nothing(ball):
    path, V, F = ball
    mesh = coverpath.read_mesh(str(path), units="m")
    assert mesh.num_faces == len(F) and mesh.num_vertices == len(V)
    np.testing.assert_array_equal(mesh.F, F)
    np.testing.assert_allclose(mesh.V, V, rtol=0, atol=1e-15)
    assert mesh.V.dtype == np.float64 and mesh.F.dtype == np.int32
    # Each access is a view on the mesh's own memory, not a copy.
    assert np.shares_memory(mesh.V, mesh.V) and np.shares_memory(mesh.F, mesh.F)
    assert mesh.V.base is not None and not mesh.V.flags.writeable
    # From arrays and back.
    again = coverpath.Mesh(mesh.V, mesh.F)
    np.testing.assert_array_equal(again.V, mesh.V)
    np.testing.assert_array_equal(again.F, mesh.F)
    assert again.report["faces"] == len(F) and again.report["closed"] is True
    assert abs(again.area_m2 - mesh.area_m2) < 1e-15
    # float64 and int32 arrays in C order are read in place, and made read-only.
    V2, F2 = np.array(V, dtype=np.float64), np.array(F, dtype=np.int32)
    in_place = coverpath.Mesh(V2, F2)
    assert np.shares_memory(in_place.V, V2) and np.shares_memory(in_place.F, F2)
    assert not V2.flags.writeable and not F2.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        V2[0, 0] = 1.0
    # Other dtypes are converted once: the caller's array stays as it was.
    F64 = np.array(F, dtype=np.int64)
    converted = coverpath.Mesh(np.array(V), F64)
    assert not np.shares_memory(converted.F, F64) and F64.flags.writeable
    np.testing.assert_array_equal(converted.F, F)


def test_a_million_faces_from_numpy_are_not_copied():
    n = 708  # an n x n grid of squares, two triangles each: 1,002,528 faces
    x, y = np.meshgrid(np.linspace(0.0, 0.2, n + 1), np.linspace(0.0, 0.2, n + 1))
    V = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    corner = (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]).ravel()
    F = np.concatenate([np.column_stack([corner, corner + 1, corner + n + 2]),
                        np.column_stack([corner, corner + n + 2, corner + n + 1])]).astype(np.int32)
    mesh = coverpath.Mesh(V, F)
    assert mesh.num_faces == 2 * n * n > 1_000_000
    assert np.shares_memory(mesh.V, V) and np.shares_memory(mesh.F, F)
    assert abs(mesh.area_m2 - 0.04) < 1e-12
    # The arrays outlive the caller's names for them: the mesh holds them.
    del V, F
    import gc

    gc.collect()
    assert mesh.V[-1, 0] == 0.2 and mesh.F.max() == (n + 1) ** 2 - 1


def test_a_view_outlives_its_mesh(ball):
    path, V, _ = ball
    vertices = coverpath.read_mesh(str(path), units="m").V
    import gc

    gc.collect()
    np.testing.assert_allclose(vertices, V, rtol=0, atol=1e-15)


def test_bad_arrays_are_value_errors():
    V, F = icosphere(1, 0.03)
    with pytest.raises(ValueError, match=r"V must have shape \(n, 3\), not \(42, 2\)"):
        coverpath.Mesh(V[:, :2], F)
    with pytest.raises(ValueError, match="F must hold integer vertex indices"):
        coverpath.Mesh(V, F.astype(np.float64))
    with pytest.raises(ValueError, match="V must hold numbers"):
        coverpath.Mesh(V.astype(str), F)
    with pytest.raises(ValueError, match="F names vertex 99, but V has 42 vertices"):
        bad = F.copy()
        bad[0, 0] = 99
        coverpath.Mesh(V, bad)
    with pytest.raises(ValueError, match="non-finite"):
        nan = V.copy()
        nan[3, 1] = np.nan
        coverpath.Mesh(nan, F)
    with pytest.raises(ValueError, match="indices in"):
        coverpath.Mesh(V, -F)
    # Any integer type of face indices is taken.
    assert coverpath.Mesh(V, F.astype(np.int64)).num_faces == len(F)


def test_the_same_segmentation_as_the_command_line(ball, tmp_path):
    path, _, _ = ball
    cli = os.environ["COVERPATH_CLI"]
    out = tmp_path / "cli"
    subprocess.run([cli, "-q", "segment", str(path), "--units", "m", "--clusters", "9", "--seed", "4", "-o", str(out)],
                   check=True)
    from_cli = json.loads((out / "segmentation.json").read_text())
    seg = coverpath.segment(coverpath.read_mesh(str(path), units="m"), num_clusters=9, seed=4)
    np.testing.assert_array_equal(seg.labels, np.array(from_cli["face_cluster"], dtype=np.int32))
    ours = seg.to_dict()
    for key in ("face_cluster", "clusters", "parameters", "metrics"):
        assert ours[key] == from_cli[key], key
    assert seg.num_clusters == 9 and seg.labels.max() == 8
    # And a different seed is a different segmentation: the comparison can fail.
    other = coverpath.segment(coverpath.read_mesh(str(path), units="m"), num_clusters=9, seed=5)
    assert not np.array_equal(other.labels, seg.labels)


def test_each_error_kind_is_its_exception_class(tmp_path, ball):
    path, _, _ = ball
    with pytest.raises(coverpath.InputError) as missing:
        coverpath.read_mesh(str(tmp_path / "nope.stl"))
    assert missing.value.kind == "file_not_found" and missing.value.exit_code == 10
    assert "nope.stl" in str(missing.value)
    (tmp_path / "bad.yaml").write_text("dwell_s: -1\n")
    with pytest.raises(coverpath.CellError, match="dwell_s"):
        coverpath.plan(str(path), units="m", cell=str(tmp_path / "bad.yaml"))
    with pytest.raises(coverpath.OptionError):
        coverpath.read_mesh(str(path), units="furlongs")
    with pytest.raises(coverpath.OptionError):
        coverpath.segment(coverpath.read_mesh(str(path), units="m"), alpha2=3.0)
    with pytest.raises(coverpath.RefusedError, match="--max-work"):
        coverpath.plan(str(path), units="m", max_work=10)
    assert issubclass(coverpath.RefusedError, coverpath.Error) and issubclass(coverpath.Error, RuntimeError)
    with pytest.raises(TypeError, match="unexpected keyword argument 'clusterz'"):
        coverpath.segment(coverpath.read_mesh(str(path), units="m"), clusterz=3)


def test_segment_releases_the_gil():
    V, F = icosphere(6, 0.05)  # 81,920 faces: long enough to watch
    mesh = coverpath.Mesh(V, F)
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    worker = threading.Thread(target=count)
    worker.start()
    start = time.perf_counter()
    seg = coverpath.segment(mesh, num_clusters=200, seed=1)
    end = time.perf_counter()
    done.set()
    worker.join()
    during = [t for t in ticks if start < t < end]
    print("segment took %.2f s; the other thread ticked %d times meanwhile" % (end - start, len(during)))
    assert seg.num_clusters == 200
    assert len(during) >= 5


def test_progress_reaches_python_and_can_stop_the_work():
    V, F = icosphere(4, 0.03)
    mesh = coverpath.Mesh(V, F)
    seen = []
    coverpath.segment(mesh, num_clusters=40, progress=lambda stage, f: seen.append((stage, f)))
    assert seen and all(stage == "segment" and 0.0 <= f <= 1.0 for stage, f in seen)

    class Stop(Exception):
        pass

    def stop(stage, fraction):
        raise Stop()

    with pytest.raises(Stop):
        coverpath.segment(mesh, num_clusters=40, progress=stop)


def test_ctrl_c_stops_a_long_stage(tmp_path):
    script = tmp_path / "long.py"
    script.write_text(
        "import sys, numpy as np\n"
        "sys.path.insert(0, %r)\n"
        "from test_coverpath import icosphere\n"
        "import coverpath\n"
        "V, F = icosphere(6, 0.05)\n"
        "mesh = coverpath.Mesh(V, F)\n"
        "print('started', flush=True)\n"
        "try:\n"
        "    for seed in range(1, 1000):  # minutes of segmentation, nearly all of it in C++\n"
        "        coverpath.segment(mesh, num_clusters=300, seed=seed)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(3)\n"
        "sys.exit(0)\n" % os.path.dirname(__file__))
    child = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True,
                             env=dict(os.environ))
    assert child.stdout.readline().strip() == "started"
    time.sleep(1.0)
    child.send_signal(signal.SIGINT)
    sent = time.perf_counter()
    try:
        code = child.wait(timeout=30)
    except subprocess.TimeoutExpired:
        child.kill()
        raise
    took = time.perf_counter() - sent
    print("stopped %.2f s after SIGINT" % took)  # printed, not asserted; a hang fails at 30 s
    assert code == 3 and child.stdout.read().strip() == "interrupted"


def test_plan_gives_the_artifacts_of_the_command_line(ball, tmp_path):
    path, _, _ = ball
    plan = coverpath.plan(str(path), units="m", num_clusters=12, seed=2)
    report = plan.to_dict()
    assert report["tool"] == "coverpath"
    assert report["preflight"]["viewpoints_estimate"] == 12
    assert 0.0 <= report["metrics"]["delivered_coverage_pct"] <= 100.0
    assert plan.artifact_names[-1] == "report.json"
    assert plan.labels.shape == (plan.to_dict()["mesh"]["faces"],)
    assert plan.viewpoint_tips.shape[1] == 3 and plan.tour_polyline.shape[1] == 3
    setups = plan.trajectories()
    assert setups and setups[0]["positions"].shape[1] == 6
    assert np.all(np.diff(setups[0]["time_s"]) >= 0)
    plan.write(str(tmp_path / "py"))
    cli = os.environ["COVERPATH_CLI"]
    subprocess.run([cli, "-q", "plan", str(path), "--units", "m", "--clusters", "12", "--seed", "2", "-o",
                    str(tmp_path / "cli")], check=True)
    for name in ("segmentation.json", "path.json", "viewpoints.json", "trajectory.json", "toolpath.yaml"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    # A Mesh in memory plans as its file does.
    from_arrays = coverpath.plan(coverpath.Mesh(*icosphere(3, 0.03)), num_clusters=12, seed=2)
    for name in ("segmentation.json", "path.json", "viewpoints.json", "trajectory.json"):
        assert from_arrays.artifact(name) == plan.artifact(name), name
    with pytest.raises(coverpath.OptionError, match="belong to read_mesh"):
        coverpath.plan(coverpath.Mesh(*icosphere(1, 0.03)), units="mm")


def test_open3d_interop(ball):
    open3d = pytest.importorskip("open3d", reason="Debian's python3-open3d is not installed")
    path, _, _ = ball
    mesh = coverpath.read_mesh(str(path), units="m")
    back = coverpath.Mesh.from_open3d(mesh.to_open3d())
    np.testing.assert_array_equal(back.F, mesh.F)
    assert isinstance(mesh.to_open3d(), open3d.geometry.TriangleMesh)


def test_stage_by_stage_gives_what_the_command_line_gives(ball, tmp_path):
    path, _, F = ball
    mesh = coverpath.read_mesh(str(path), units="m")
    seg = coverpath.segment(mesh, num_clusters=10, seed=3)
    seg.write(str(tmp_path / "segmentation.json"))
    geodesics = coverpath.cluster_geodesics(mesh, seg)
    pairs = geodesics.pairs
    assert pairs.shape[1] == 2 and np.all(pairs[:, 0] < pairs[:, 1])
    assert np.all(geodesics.lengths_m > 0.0)
    first = geodesics.path(0)
    np.testing.assert_allclose(first[0], seg.generators[pairs[0, 0]], atol=1e-12)
    np.testing.assert_allclose(first[-1], seg.generators[pairs[0, 1]], atol=1e-12)
    # On a sphere no path is shorter than the chord.
    assert geodesics.lengths_m[0] >= np.linalg.norm(first[-1] - first[0]) - 1e-12
    tour = coverpath.tour(mesh, seg, geodesics)
    assert sorted(tour.order) == list(range(10))
    assert tour.length_m >= tour.lower_bound_m - 1e-12
    view = coverpath.plan_viewpoints(mesh, seg)
    assert len(view) == 10
    np.testing.assert_allclose(np.linalg.norm(view.positions - view.surface_points, axis=1), 0.05, rtol=1e-9)  # r_s
    np.testing.assert_allclose(np.linalg.norm(view.directions, axis=1), 1.0, rtol=1e-12)
    robot = coverpath.plan_robot(mesh, view, tour)
    assert robot.reachable + robot.corrected + robot.unrecoverable == 10
    trajectory = robot.trajectory(0)
    assert trajectory["positions"].shape == (len(trajectory["time_s"]), 6)
    assert np.all(np.diff(trajectory["time_s"]) >= 0)
    metrics = coverpath.metrics(mesh, seg, viewpoints=view, robot=robot)
    assert metrics["per_face"]["delivered"].shape == (len(F),)
    assert 0.0 < metrics["delivered"]["coverage_pct"] <= metrics["planned"]["coverage_pct"] + 1e-9

    # The command line on the same segmentation, without fill-in viewpoints.
    cli = os.environ["COVERPATH_CLI"]
    out = tmp_path / "cli"
    subprocess.run([cli, "-q", "plan", str(path), "--units", "m", "--segmentation", str(tmp_path / "segmentation.json"),
                    "--coverage-target", "0", "-o", str(out)], check=True)
    assert json.loads((out / "path.json").read_text()) == tour.to_dict()
    assert json.loads((out / "trajectory.json").read_text()) == robot.to_dict()
    from_cli = json.loads((out / "viewpoints.json").read_text())["viewpoints"]
    np.testing.assert_array_equal(np.array([v["position"] for v in from_cli]), view.positions)
    report = json.loads((out / "report.json").read_text())["metrics"]
    assert report["coverage_pct"] == pytest.approx(metrics["coverage"]["coverage_pct"], abs=1e-9)
    assert report["planned_coverage_pct"] == pytest.approx(metrics["planned"]["coverage_pct"], abs=1e-9)
    assert report["delivered_coverage_pct"] == pytest.approx(metrics["delivered"]["coverage_pct"], abs=1e-9)


def test_stages_refuse_results_of_another_mesh_or_segmentation(ball):
    path, V, F = ball
    mesh = coverpath.read_mesh(str(path), units="m")
    seg = coverpath.segment(mesh, num_clusters=6, seed=1)
    other_seg = coverpath.segment(mesh, num_clusters=6, seed=2)
    geodesics = coverpath.cluster_geodesics(mesh, seg)
    with pytest.raises(ValueError, match="another segmentation"):
        coverpath.tour(mesh, other_seg, geodesics)
    with pytest.raises(ValueError, match="another mesh"):
        coverpath.plan_viewpoints(coverpath.Mesh(V, F), seg)
    with pytest.raises(TypeError, match="unexpected keyword argument 'standof_m'"):
        coverpath.plan_viewpoints(mesh, seg, standof_m=0.02)
    with pytest.raises(coverpath.OptionError, match="kernel must be"):
        coverpath.cluster_geodesics(mesh, seg, kernel="fast")
    # CGAL's kernel, the oracle, gives the same lengths.
    cgal = coverpath.cluster_geodesics(mesh, seg, kernel="cgal")
    np.testing.assert_array_equal(cgal.pairs, geodesics.pairs)
    np.testing.assert_allclose(cgal.lengths_m, geodesics.lengths_m, rtol=1e-6)
