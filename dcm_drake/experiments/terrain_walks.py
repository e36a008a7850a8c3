"""3-D walks of the humanoid: the paper's staircase (Fig. 17) and a field of blocks.

Nothing is special-cased for height: footholds on the treads / block tops, VRPs
``delta_z_vrp`` above them, 3-D DCM references, the same DCM tracking and force QP
(the point of the paper); only the swing feet clear the ground they pass over.
"""

from __future__ import annotations

from pathlib import Path


from dcm_drake.builders.humanoid_walk import WalkSettings
from dcm_drake.core.footstep_plan import FIG17_HEIGHT_DIFFERENCES_CM
from dcm_drake.core.terrain import BlockField, Staircase, Terrain
from dcm_drake.experiments.walk import WalkResult, run_walk

FIG17_STAIRS = Staircase(height_differences=tuple(h / 100 for h in FIG17_HEIGHT_DIFFERENCES_CM),
                         tread_depth=0.30, first_tread_x=0.30, width=1.2)
"""The Fig. 17 sequence: treads 0.30 m deep (the 0.22 m foot plus 4 cm either side)."""

ROUGH_BLOCKS = BlockField(n_columns=10, block_length=0.30, block_width=0.19, height_range=0.05, seed=7)
"""Ten columns of 0.30 x 0.19 m blocks at heights uniform in +/-5 cm (seed 7)."""

STAIRS_SETTINGS = dict(swing_clearance=0.05, delta_z_vrp=0.78)
"""On stairs the CoM is kept 5 cm lower than in the nominal stance (``delta_z_vrp`` is
the paper's kinematic design parameter): stepping 18 cm down from a tread then needs
0.83 m of the 0.88 m leg instead of a stretched knee."""


def run_terrain_walk(terrain: Terrain, settings: WalkSettings, *, t_step: float = 0.8, t_ds: float = 0.2,
                     **kwargs) -> WalkResult:
    plan = terrain.plan(t_step=t_step, t_ds=t_ds)
    return run_walk(plan, settings, terrain=terrain, **kwargs)


def plot_3d(result: WalkResult, terrain: Terrain, path: Path, title: str = "") -> None:
    """DCM, VRP and CoM paths over the terrain (3-D view, as Fig. 15/17)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _, dcm = result.logs["dcm"]
    _, dcm_d = result.logs["dcm_desired"]
    _, com = result.logs["com"]
    _, ecmp = result.logs["ecmp_desired"]
    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(111, projection="3d")
    for b in terrain.boxes():
        xs = [b.x_min, b.x_max, b.x_max, b.x_min, b.x_min]
        ys = [b.y_min, b.y_min, b.y_max, b.y_max, b.y_min]
        ax.plot(xs, ys, [b.top] * 5, color="0.5", lw=0.8)
    ax.plot(*dcm_d.T, "k", lw=1.5, label="DCM desired")
    ax.plot(*dcm.T, "b", lw=1.0, label="DCM real")
    ax.plot(*com.T, "g", lw=1.0, label="CoM")
    ax.plot(*ecmp.T, "m", lw=1.0, label="eCMP desired")
    for f in result.walk.plan.steps:
        ax.scatter(*f.position, color="k", s=10)
    ax.set_xlabel("x [m]"); ax.set_ylabel("y [m]"); ax.set_zlabel("z [m]")
    ax.set_box_aspect((3, 1, 1))
    ax.legend(loc="upper left")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
