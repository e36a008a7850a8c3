"""PIP scenario files (``dcm-walk pip``): a mapping ``pip: {...}`` whose keys are the
fields of :class:`dcm_drake.experiments.pip.PipScenarioParams`, checked and converted
(tuples from lists, terrain paths relative to the file)."""

# No "from __future__ import annotations": yaml_load_typed needs real (non-string) type hints.

import dataclasses
import re
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_dump, yaml_load_typed

from dcm_drake.errors import InvalidInputError
from dcm_drake.experiments.pip import PipScenarioParams
from dcm_drake.formats.yaml_types import check_schema, mirror, source_fields
from dcm_drake.scenario.schema import Scenario
from dcm_drake.scenario.yaml_io import _one_line, apply_override, read_yaml

PIP_TOP_KEYS = ("name", "description", "pip")
PIP_INT_CAP = 10 ** 6
"""The magnitude cap of a PIP scenario's integers (``n_steps``, ``n_preview``)."""


def load_pip_scenario(path: str | Path | None = None, overrides=(), *, where: str | None = None):
    """``(name, PipScenarioParams)`` from a PIP scenario file (``None``: the paper's
    defaults). The file holds ``name``, ``description`` and ``pip: {field: value}`` with
    the fields of :class:`~dcm_drake.experiments.pip.PipScenarioParams` (tuples as lists;
    ``terrain``: ``flat``, ``""`` for the default terrain, or a terrain YAML relative to
    the file). ``overrides`` as in :func:`load_scenario` (keys ``pip.<field>``)."""
    if path is None:
        data, where, base, stem = {}, where or "pip", None, "pip"
    else:
        path = Path(path)
        where = str(path) if where is None else where
        data = read_yaml(path, where)
        data = {} if data is None else data
        base, stem = path.resolve().parent, path.stem
    for key, value in overrides:
        data = apply_override(data, key, value, where)
    return pip_params_from_data(data, where=where, base_dir=base, default_name=stem)


Pip = mirror(PipScenarioParams, "Pip", "The ``pip`` section of a PIP scenario file (tuples as lists; "
             "``terrain``: ``flat``, ``\"\"`` for the default terrain, or a terrain YAML relative to the file)",
             hints={"terrain": str}, module=__name__,
             rules={"replan_tolerance": {"allow_inf": True},  # inf: adjust once per step (the paper)
                    "n_steps": {"max_abs": PIP_INT_CAP}, "n_preview": {"max_abs": PIP_INT_CAP}})


@dataclass
class PipFile:
    """A PIP scenario file: ``name``, ``description`` and the ``pip`` section."""

    name: str = ""
    description: str = ""
    pip: Pip = field(default_factory=Pip)


def pip_params_from_data(data, *, where: str = "pip", base_dir=None, default_name: str = "pip"):
    """``(name, PipScenarioParams)`` from the untyped content of a PIP scenario file: checked
    (:func:`~dcm_drake.formats.yaml_types.check_schema`), loaded with ``yaml_load_typed``,
    converted. Raises :class:`InvalidInputError` for bad input and nothing else of its own."""
    if isinstance(data, dict):
        humanoid = {f.name for f in dataclasses.fields(Scenario)} - set(PIP_TOP_KEYS)
        for key in data:
            if key in humanoid:
                raise InvalidInputError(f"{where}: {key}", f"unknown key (expected one of: {', '.join(PIP_TOP_KEYS)})"
                                        " (humanoid scenarios run with `dcm-walk walk`)")
        if data.get("pip", {}) is None:
            data = dict(data, pip={})
    check_schema(PipFile, data, where)
    try:
        typed = yaml_load_typed(schema=PipFile, data=yaml_dump(data), allow_yaml_with_no_schema=False,
                                allow_schema_with_no_yaml=True)
    except Exception as error:  # the schema check above should have caught it
        raise InvalidInputError(where, f"does not match the PIP scenario schema: {_one_line(error)}") from None
    kwargs = source_fields(typed.pip)
    terrain = kwargs["terrain"]
    if terrain == "":
        kwargs.pop("terrain")
    elif terrain != "flat" and "terrain" in data.get("pip", {}):
        p = Path(terrain)
        if not p.is_absolute() and base_dir is not None:
            p = Path(base_dir) / p
        if not p.is_file():
            raise InvalidInputError(f"{where}: pip.terrain", "terrain file not found ('flat', '' for the "
                                    "default terrain, or a terrain YAML)", terrain)
        kwargs["terrain"] = str(p)
    try:
        params = PipScenarioParams(**kwargs)
        params.load_terrain()
    except InvalidInputError as error:
        field_name = re.sub(r"^PipScenarioParams\.", "pip.", error.field)
        if field_name == error.field:
            raise InvalidInputError(f"{where}: pip", str(error)) from None
        raise InvalidInputError(f"{where}: {field_name}", error.bound, error.value) from None
    return typed.name or default_name, params
