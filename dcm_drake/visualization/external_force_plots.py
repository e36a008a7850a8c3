"""The external-force figure (PNG): the lateral DCM error of a walk pulled sideways, the force
unknown, estimated by the observer, and known (Sec. II's eCMP); and the vertical offset of the
simulated robot's DCM while it carries a payload its model lacks, against eqs. (40) + (43)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dcm_drake.visualization.figures import subplots


@dataclass(frozen=True)
class ErrorSeries:
    """One run: ``label``, times ``t`` [s] and DCM error ``e`` (n x 3) [m]; ``end`` the fall
    time or None."""

    label: str
    t: np.ndarray
    e: np.ndarray
    end: float | None = None


def plot_external_forces(pull: list[ErrorSeries], window: tuple[float, float], carry: list[ErrorSeries],
                         predictions: dict[str, float], path: Path) -> None:
    """Left: ``pull`` runs' lateral DCM error (controller's DCM less its reference), the force
    ``window`` shaded. Right: ``carry`` runs' vertical offset of the simulated robot's DCM from
    the reference, with the ``predictions`` (label -> offset [m]) as dashed lines."""
    fig, (left, right) = subplots(1, 2, figsize=(13, 4.6))
    left.axvspan(*window, color="0.88", label="30 N pull")
    for s, colour in zip(pull, ("tab:red", "tab:blue", "tab:green")):
        left.plot(s.t, 1e3 * s.e[:, 1], color=colour, lw=1.0,
                  label=s.label + ("" if s.end is None else f" (falls at {s.end:.2f} s)"))
    left.set_title("walking 10 x 0.3 m, 30 N lateral on the torso: lateral DCM error")
    left.set_xlabel("t [s]")
    left.set_ylabel("xi_y - xi_d,y [mm]")
    left.set_ylim(-120, 320)
    for s, colour in zip(carry, ("tab:red", "tab:blue")):
        right.plot(s.t, 1e3 * s.e[:, 2], color=colour, lw=1.0, label=s.label)
    for (label, value), colour in zip(predictions.items(), ("tab:red", "tab:blue")):
        right.axhline(1e3 * value, color=colour, ls="--", lw=1.0, label=label)
    right.set_title("carrying an unknown 8 kg at the torso: vertical DCM offset")
    right.set_xlabel("t [s]")
    right.set_ylabel("xi_z (simulated robot) - xi_d,z [mm]")
    for ax in (left, right):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
