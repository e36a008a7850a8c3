"""Visualisation helpers (Meshcat recordings).

- :mod:`.walk_markers`: footholds and DCM / VRP / eCMP markers of a humanoid walk
  (``WalkMarkers``, ``add_walk_markers``), animated so that recordings show them;
- :mod:`.recording`: save a Meshcat recording as HTML, and inspect such a page in
  headless Chromium (``inspect_recording``);
- :mod:`.pip_meshcat`: the recording of a PIP walk.

Nothing is imported here: each module pulls in pydrake (and, for inspection,
Playwright) only when used.
"""
