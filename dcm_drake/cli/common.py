"""What every ``dcm-walk`` command shares: exit codes, the parser classes, the output
list, the checks of options (before anything runs) and the generic log writer. A leaf:
it imports nothing else of :mod:`dcm_drake.cli`."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from dcm_drake.errors import InvalidInputError
from dcm_drake.scenario.files import resolve_scenario_path
from dcm_drake.scenario.schema import SEED_MAX
from dcm_drake.scenario.yaml_io import parse_override

PROG = "dcm-walk"
REPO_DIR = Path(__file__).resolve().parents[2]
EXIT_OK, EXIT_FELL, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (``dcm-walk walk: error: ...``), exit status 2."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    pass


def add_command(sub, name: str, help: str, description: str, func) -> argparse.ArgumentParser:
    """The parser of ``dcm-walk NAME`` (``description`` as written, line breaks kept) that runs
    ``func(args)``."""
    p = sub.add_parser(name, help=help, formatter_class=_Formatter, description=description)
    p.set_defaults(func=func)
    return p


def _add_common(p: argparse.ArgumentParser, *, plots: str | None, log: str | None, out: str, quiet: str) -> None:
    """The ``output`` group: ``--plots`` and ``--log`` (where the command has them, i.e. given
    their help), ``--out``, ``--quiet``, ``--debug``."""
    g = p.add_argument_group("output")
    if plots:
        g.add_argument("--plots", type=Path, metavar="DIR", help=plots)
    if log:
        g.add_argument("--log", type=Path, metavar="FILE", help=log)
    g.add_argument("--out", type=Path, metavar="DIR", help=out)
    g.add_argument("--quiet", action="store_true", help=quiet)
    g.add_argument("--debug", action="store_true", help="print the traceback of an error (bad input too)")


class _Output:
    """Notes (silenced by --quiet), results (always) and the list of written paths."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.written: list[Path] = []

    def note(self, text: str) -> None:
        if not self.quiet:
            print(text, flush=True)

    def result(self, text: str) -> None:
        print(text, flush=True)

    def wrote(self, path: Path) -> None:
        self.written.append(Path(path))

    def print_written(self) -> None:
        for path in self.written:
            print(f"wrote {path}")

    def finish(self, result: str, written=()) -> None:
        """The end of a command: ``result``, then every path written (``written`` and those before)."""
        self.result(result)
        for path in written:
            self.wrote(path)
        self.print_written()


# ---- checks of options (before anything runs) --------------------------------------------------
def check_output_file(option: str, path: Path | None, suffixes: tuple[str, ...]) -> None:
    if path is None:
        return
    if path.suffix.lower() not in suffixes:
        raise InvalidInputError(option, f"must end in {' or '.join(suffixes)}", str(path))
    if path.is_dir():
        raise InvalidInputError(option, "is a folder; give a file name", str(path))
    _check_parent(option, path)


def check_output_dir(option: str, path: Path | None) -> None:
    if path is None:
        return
    if path.exists() and not path.is_dir():
        raise InvalidInputError(option, "exists and is not a folder", str(path))
    _check_parent(option, path)


def check_outputs(args) -> None:
    """The output options the command has, in this order: ``--record`` (.html), ``--log``
    (.npz or .csv), ``--plots`` and ``--out`` (folders); each must be creatable."""
    check_output_file("--record", getattr(args, "record", None), (".html",))
    check_output_file("--log", getattr(args, "log", None), (".npz", ".csv"))
    check_output_dir("--plots", getattr(args, "plots", None))
    check_output_dir("--out", getattr(args, "out", None))


def _check_parent(option: str, path: Path) -> None:
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InvalidInputError(option, f"cannot be created: {parent} is not a folder", str(path))
            return


def check_positive_option(option: str, value: float | None, unit: str = "") -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise InvalidInputError(option, f"must be finite and > 0{' ' + unit if unit else ''}", value)


def check_seed(value: int | None) -> None:
    if value is not None and not 0 <= value <= SEED_MAX:
        raise InvalidInputError("--seed", f"must be an integer in [0, {SEED_MAX}]", value)


def _scenario_path(args) -> Path:
    if args.name and args.scenario:
        raise InvalidInputError("--scenario", f"give the scenario once (SCENARIO = {args.name!r} was given too)",
                                args.scenario)
    return resolve_scenario_path(args.scenario or args.name or "flat")


def _overrides(args) -> list[tuple[str, object]]:
    return [parse_override(text) for text in args.overrides]


def _display_path(path: Path) -> str:
    """A shipped scenario's path as the user sees it (relative to the working folder if inside)."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _aligned(times: np.ndarray, log) -> np.ndarray:
    """``log``'s data at ``times`` (the last sample at or before each time)."""
    t, data = log
    if len(t) == len(times) and np.array_equal(t, times):
        return data
    index = np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, max(len(t) - 1, 0))
    return data[index] if len(t) else np.full((len(times), data.shape[1]), np.nan)


def write_npz_log(logs: dict, times: np.ndarray, path: Path) -> None:
    """``--log FILE.npz``: every log by name, plus ``time`` and ``<name>_time`` where a log's
    times differ from ``times``."""
    arrays = {"time": times}
    for name, (t, data) in logs.items():
        arrays[name] = data
        if not (len(t) == len(times) and np.array_equal(t, times)):
            arrays[f"{name}_time"] = t
    np.savez_compressed(path, **arrays)


def write_generic_log(logs: dict, path: Path) -> None:
    """``--log`` of runs whose logs are not the humanoid's: ``.npz`` (arrays by name, ``time``,
    ``<name>_time``) or ``.csv`` (``t`` and every log's components, named ``<log>_x/y/z`` for
    3-vectors, else ``<log>_<i>``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(logs)
    times = logs[names[0]][0]
    if path.suffix.lower() == ".npz":
        write_npz_log(logs, times, path)
        return
    header, blocks = ["t"], [times[:, None]]
    for name in names:
        data = np.asarray(_aligned(times, logs[name]), dtype=float).reshape(len(times), -1)
        blocks.append(data)
        header += [f"{name}_{a}" for a in "xyz"] if data.shape[1] == 3 else [f"{name}_{i}" for i in
                                                                               range(data.shape[1])]
    np.savetxt(path, np.hstack(blocks), delimiter=",", header=",".join(header), comments="", fmt="%.9g")
