"""coverpath: coverage path planning on 3D surfaces, from Python.

    import coverpath
    mesh = coverpath.read_mesh("part.stl")           # V, F as numpy arrays, metres
    seg = coverpath.segment(mesh, seed=1)            # labels per face, generators
    geo = coverpath.cluster_geodesics(mesh, seg)     # stage by stage...
    tour = coverpath.tour(mesh, seg, geo)
    view = coverpath.plan_viewpoints(mesh, seg)
    robot = coverpath.plan_robot(mesh, view, tour, cell="cell.yaml")
    coverpath.metrics(mesh, seg, viewpoints=view, robot=robot)["delivered"]
    plan = coverpath.plan("part.stl", cell="cell.yaml")
    plan.report["metrics"]["delivered_coverage_pct"]
    plan.write("out")                                # the artifacts `coverpath plan` writes

Errors are coverpath.Error and its subclasses (InputError, CellError,
RefusedError, OptionError, OutputError), each with `kind` and `exit_code` as
the command line reports them (docs/cli.md). See docs/python.md.
"""

import json as _json

import numpy as _np

from ._coverpath import (  # noqa: F401
    CellError,
    Error,
    Geodesics,
    InputError,
    Mesh,
    OptionError,
    OutputError,
    Plan,
    RefusedError,
    RobotPlan,
    Segmentation,
    Tour,
    Viewpoints,
    __version__,
    cluster_geodesics,
    metrics,
    plan,
    plan_robot,
    plan_viewpoints,
    read_mesh,
    segment,
    tour,
)

__all__ = [
    "CellError", "Error", "Geodesics", "InputError", "Mesh", "OptionError", "OutputError", "Plan", "RefusedError",
    "RobotPlan", "Segmentation", "Tour", "Viewpoints", "__version__", "cluster_geodesics", "metrics", "plan",
    "plan_robot", "plan_viewpoints", "read_mesh", "segment", "tour",
]


def _trajectories(self):
    """Per setup, its timed joint trajectory as numpy arrays (trajectory.json)."""
    data = _json.loads(self.artifact("trajectory.json"))
    # One setup: the file is its trajectory; several: a list of them.
    listed = data["setups"] if "setups" in data else [{"label": "as the cell places it", "trajectory": data}]
    setups = []
    for setup in listed:
        t = setup["trajectory"]
        points = t["points"]
        setups.append({
            "label": setup["label"],
            "instruction": setup.get("instruction", ""),
            "joint_names": t["joint_names"],
            "time_s": _np.array([p["time_from_start"] for p in points]),
            "positions": _np.array([p["positions"] for p in points]),
            "velocities": _np.array([p["velocities"] for p in points]),
            "accelerations": _np.array([p["accelerations"] for p in points]),
            "dwells": t["dwells"],
        })
    return setups


Plan.trajectories = _trajectories


def _mesh_from_open3d(cls, o3d_mesh):
    """A Mesh from an open3d.geometry.TriangleMesh (its units taken as metres)."""
    return cls(_np.asarray(o3d_mesh.vertices, dtype=_np.float64), _np.asarray(o3d_mesh.triangles, dtype=_np.int32))


def _mesh_to_open3d(self):
    """This mesh as an open3d.geometry.TriangleMesh (needs Debian's python3-open3d)."""
    import open3d  # noqa: PLC0415 - optional

    return open3d.geometry.TriangleMesh(open3d.utility.Vector3dVector(_np.array(self.V)),
                                        open3d.utility.Vector3iVector(_np.array(self.F)))


Mesh.from_open3d = classmethod(_mesh_from_open3d)
Mesh.to_open3d = _mesh_to_open3d
