#!/usr/bin/env python3
"""The humanoid walks over a field of flat blocks at random heights (+/-5 cm, seeded),
footholds on the block tops.

    python diagrams/rough.py --out out/rough --record out/rough.html
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from stairs import main as walk_terrain  # noqa: E402

from dcm_drake.experiments.terrain_walks import ROUGH_BLOCKS, STAIRS_SETTINGS  # noqa: E402

if __name__ == "__main__":
    sys.exit(walk_terrain(terrain=ROUGH_BLOCKS, name="rough", extra=STAIRS_SETTINGS))
