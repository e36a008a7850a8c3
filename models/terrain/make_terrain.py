#!/usr/bin/env python3
"""Write the terrains of the 3-D walks as SDFormat models (collision and visual boxes):

* ``fig17_stairs.sdf``: the paper's staircase (Fig. 17), from
  :data:`dcm_drake.experiments.terrain_walks.FIG17_STAIRS`;
* ``rough_blocks.sdf``: the block field of ``diagrams/rough.py``
  (:data:`dcm_drake.experiments.terrain_walks.ROUGH_BLOCKS`).

The walks build the same geometry from those descriptions directly
(:func:`dcm_drake.builders.terrain.add_terrain`); these files serve other tools.

    python models/terrain/make_terrain.py [--check]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEPTH = 1.0  # every box reaches this far below its top (solid risers)


def terrain_sdf(terrain, name: str) -> str:
    """A static SDFormat model of ``terrain``'s floor and boxes."""
    lines = ['<?xml version="1.0"?>', '<sdf version="1.9">', f'  <model name="{name}">', '    <static>true</static>',
             '    <link name="terrain">']

    def box(label, cx, cy, top, sx, sy, rgba):
        pose = f"{cx:.6g} {cy:.6g} {top - DEPTH / 2:.6g} 0 0 0"
        size = f"{sx:.6g} {sy:.6g} {DEPTH:.6g}"
        for kind in ("collision", "visual"):
            lines.append(f'      <{kind} name="{label}_{kind}">')
            lines.append(f"        <pose>{pose}</pose>")
            lines.append(f"        <geometry><box><size>{size}</size></box></geometry>")
            if kind == "visual":
                lines.append(f"        <material><diffuse>{rgba}</diffuse></material>")
            lines.append(f"      </{kind}>")

    box("floor", 0.0, 0.0, terrain.floor, 200.0, 200.0, "0.55 0.6 0.55 1")
    for i, b in enumerate(terrain.boxes()):
        shade = 0.45 + 0.25 * ((i * 0.618) % 1.0)
        box(f"box_{i}", 0.5 * (b.x_min + b.x_max), 0.5 * (b.y_min + b.y_max), b.top, b.x_max - b.x_min,
            b.y_max - b.y_min, f"{shade:.3f} {0.95 * shade:.3f} {0.85 * shade:.3f} 1")
    lines += ["    </link>", "  </model>", "</sdf>", ""]
    return "\n".join(lines)


def models() -> dict[str, str]:
    from dcm_drake.experiments.terrain_walks import FIG17_STAIRS, ROUGH_BLOCKS

    return {"fig17_stairs.sdf": terrain_sdf(FIG17_STAIRS, "fig17_stairs"),
            "rough_blocks.sdf": terrain_sdf(ROUGH_BLOCKS, "rough_blocks")}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check that the files are up to date")
    args = parser.parse_args(argv)
    stale = []
    for name, text in models().items():
        path = HERE / name
        if args.check:
            if not path.is_file() or path.read_text() != text:
                stale.append(name)
        else:
            path.write_text(text)
            print(f"wrote {path}")
    if stale:
        print("out of date: " + ", ".join(stale) + " (run python models/terrain/make_terrain.py)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
