"""docs/img/distances_passage.png: the three distances on arena passage, side by side.

MOPSO at the default budget (10,000 evaluations per step), one seed; the lattice panel is
drawn over the lattice's cost-to-go (least over heading). Usage, from the repository root:
    python docs/img/distances_passage.py [SEED]      (the committed figure: seed 1)
"""

import sys
import tempfile

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from boxpush import ModelParams, PlanSettings, load_arena, plan  # noqa: E402
from boxpush.distances import LatticeDistance, LatticeSettings  # noqa: E402
from boxpush.kinematics import box_corners  # noqa: E402
from boxpush.mopso import MOPSO  # noqa: E402

arena = load_arena("passage")
model = ModelParams()
seed = int(sys.argv[1]) if len(sys.argv) > 1 else 1
settings = LatticeSettings(cache_dir=tempfile.mkdtemp())
values, (xmin, ymin, xmax, ymax) = LatticeDistance(arena, model, settings).cost_map()
fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
for ax, dist in zip(axes, ["euclidean", "geodesic", "lattice"], strict=True):
    traj = plan(arena, lambda: MOPSO(pop_size=100), seed,
                PlanSettings(evaluations=10_000, distance=dist, lattice=settings),
                keep_history=False)
    print(dist, traj.status, len(traj.steps), traj.final_pose.round(2), flush=True)
    if dist == "lattice":
        ax.imshow(np.where(np.isfinite(values), values, np.nan).T, origin="lower",
                  extent=(xmin, xmax, ymin, ymax), cmap="viridis", alpha=0.6)
    for poly in arena.obstacles:
        ax.add_patch(Polygon(poly, color="0.4"))
    path = traj.path()
    for pose in path:
        ax.add_patch(Polygon(box_corners(pose, model), fill=False, ec="tab:blue", lw=0.8))
    ax.plot(path[:, 0], path[:, 1], "-o", ms=2, color="tab:red")
    ax.plot(*arena.goal, "g*", ms=14)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.set_title(f"planner.distance={dist}: {traj.status} after {len(traj.steps)} steps")
fig.suptitle(f"arena passage (1.1 m wide, entered off-axis), MOPSO, seed {seed}, 10,000 "
             "evaluations per step; lattice panel: its cost-to-go (least over heading)")
fig.tight_layout()
fig.savefig("docs/img/distances_passage.png", dpi=80)
