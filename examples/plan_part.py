#!/usr/bin/env python3
"""Plan a part from Python and look at the plan with numpy (docs/python.md).

    PYTHONPATH=build/python python3 examples/plan_part.py PART.stl [--cell examples/cell_setups.yaml] [-o OUT]

With matplotlib installed (Debian's python3-matplotlib) it also saves
OUT/plan.png: the part's vertices, the viewpoints' nozzle tips and the tour.
"""

import argparse
import sys
import time

import numpy as np

import coverpath


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("part")
    parser.add_argument("--cell", default=None)
    parser.add_argument("--units", default="auto")
    parser.add_argument("-o", "--out", default="plan-out")
    args = parser.parse_args()

    mesh = coverpath.read_mesh(args.part, units=args.units)
    print(f"{mesh.path}: {mesh.num_faces} faces, {mesh.area_m2 * 1e4:.1f} cm², units {mesh.units} ({mesh.units_reason})")

    def progress(stage, fraction):  # called at most every 50 ms
        print(f"\r  {stage:>20s} {100 * fraction:5.1f} %", end="", file=sys.stderr, flush=True)

    start = time.perf_counter()
    try:
        plan = coverpath.plan(args.part, cell=args.cell, units=args.units, progress=progress)
    except coverpath.Error as error:  # a refusal or a bad input: the message says what to do
        print(f"\n{type(error).__name__} ({error.kind}, exit code {error.exit_code}): {error}", file=sys.stderr)
        return error.exit_code
    print(f"\r  planned in {time.perf_counter() - start:.1f} s" + " " * 20, file=sys.stderr)

    metrics = plan.report["metrics"]
    robot = plan.report["robot"]
    print(f"planned coverage {metrics['planned_coverage_pct']:.1f} %, delivered by the program "
          f"{metrics['delivered_coverage_pct']:.1f} %, {robot['kept_viewpoints']} viewpoints executed in "
          f"{robot['execution_s']:.0f} s")

    # numpy: how far the nozzle tips stand from the generators they aim at.
    tips, aims = plan.viewpoint_tips, plan.generators
    standoff = np.linalg.norm(tips - aims[: len(tips)], axis=1)
    print(f"standoff: {1e3 * standoff.min():.1f} to {1e3 * standoff.max():.1f} mm")
    for setup in plan.trajectories():
        speed = np.abs(setup["velocities"]).max(axis=0)
        print(f"setup '{setup['label']}': {setup['time_s'][-1]:.0f} s, top joint speeds {np.round(speed, 2)} rad/s")

    plan.write(args.out, force=True)
    print(f"artifacts in {args.out}/ (report.html shows them)")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return 0
    figure = plt.figure(figsize=(7, 7))
    axes = figure.add_subplot(projection="3d")
    v = mesh.V[:: max(1, mesh.num_vertices // 5000)]
    axes.scatter(v[:, 0], v[:, 1], v[:, 2], s=0.2, c="0.6")
    axes.scatter(tips[:, 0], tips[:, 1], tips[:, 2], s=4, c="tab:red", label="nozzle tips")
    tour = plan.tour_polyline
    axes.plot(tour[:, 0], tour[:, 1], tour[:, 2], lw=0.6, c="tab:blue", label="geodesic tour")
    axes.set_box_aspect(np.ptp(mesh.V, axis=0))
    axes.legend()
    figure.savefig(f"{args.out}/plan.png", dpi=120)
    print(f"picture in {args.out}/plan.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
