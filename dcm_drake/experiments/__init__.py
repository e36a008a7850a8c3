"""The paper's experiments as functions (the scripts in ``diagrams/`` and the CLI call them)."""
