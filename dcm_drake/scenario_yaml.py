"""The YAML side of the scenario files: reading a file, ``KEY=VALUE`` overrides, the
strict check of untyped data against a dataclass schema (precise key paths in the
messages) and the typed value back to untyped data (variants tagged)."""

import dataclasses
import math
import re
import types
import typing
from pathlib import Path
from typing import Union

from dcm_drake.errors import InvalidInputError
from dcm_drake.scenario_schema import MAX_STEPS


def read_yaml(path: str | Path, where: str | None = None):
    """The untyped content of a YAML file; :class:`InvalidInputError` for a missing file
    or a syntax error (naming the line)."""
    from pydrake.common.yaml import yaml_load

    path = Path(path)
    where = str(path) if where is None else where
    if not path.is_file():
        raise InvalidInputError(where, "file not found")
    try:
        return yaml_load(filename=str(path))
    except Exception as error:  # yaml.YAMLError, UnicodeDecodeError, ...
        raise InvalidInputError(where, f"cannot parse YAML: {_one_line(error)}") from None


def apply_override(data, key: str, value, where: str = "--set"):
    """``data`` with ``key`` (dotted, list items as ``[i]``: ``perturbations.pushes[0].t_start``)
    set to ``value``. Missing mappings on the way are created; anything else that is in
    the way raises :class:`InvalidInputError`."""
    if data is None:
        data = {}
    parts = _split_key(key)
    if not parts:
        raise InvalidInputError(f"{where}: {key!r}", "needs a key such as controller.k_xi")
    node = data
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        label = _join_key(parts[:i + 1])
        if isinstance(part, int):
            if not isinstance(node, list) or not -len(node) <= part < len(node):
                raise InvalidInputError(f"{where}: {label}", "no such list item", None)
            if last:
                node[part] = value
            else:
                node = node[part]
        else:
            if not isinstance(node, dict):
                above = _join_key(parts[:i]) or "<top level>"
                raise InvalidInputError(f"{where}: {above}", f"must be a mapping (to set {key})", node)
            if last:
                node[part] = value
            else:
                if node.get(part) is None:
                    node[part] = {}
                node = node[part]
    return data


def parse_override(text: str, where: str = "--set") -> tuple[str, object]:
    """``"KEY=VALUE"`` -> ``(KEY, VALUE parsed as YAML)``."""
    from pydrake.common.yaml import yaml_load

    if "=" not in text:
        raise InvalidInputError(where, "must read KEY=VALUE (e.g. controller.k_xi=3)", text)
    key, _, raw = text.partition("=")
    key = key.strip()
    if not key or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*(\[-?\d+\])*(\.[A-Za-z_][A-Za-z0-9_]*(\[-?\d+\])*)*",
                                   key):
        raise InvalidInputError(where, "KEY must be dotted names (list items as [i]), "
                                "e.g. perturbations.pushes[0].t_start", text)
    try:
        value = yaml_load(data=f"value: {raw}")["value"] if raw.strip() else None
    except Exception as error:
        raise InvalidInputError(where, f"VALUE is not valid YAML: {_one_line(error)}", text) from None
    return key, value


def _split_key(key: str) -> list:
    parts = []
    for name in key.split("."):
        m = re.fullmatch(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[-?\d+\])*)", name)
        if not m:
            return []
        parts.append(m.group(1))
        parts.extend(int(i) for i in re.findall(r"\[(-?\d+)\]", m.group(2)))
    return parts


def _join_key(parts) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _one_line(error: Exception) -> str:
    text = " ".join(str(error).split())
    return text if len(text) <= 300 else text[:297] + "..."


def check_schema(schema, data, where: str, prefix: str = "") -> None:
    """Check untyped ``data`` against dataclass ``schema``: a mapping with known keys (and
    the ``_required`` ones), values of the right types, numbers finite."""
    label = prefix.rstrip(".") or "<top level>"
    names = [f.name for f in dataclasses.fields(schema)]
    if not isinstance(data, dict):
        raise InvalidInputError(f"{where}: {label}", f"must be a mapping (keys: {', '.join(names)})", data)
    hints = typing.get_type_hints(schema)
    for key in data:
        if key == "_tag":
            continue
        if not isinstance(key, str) or key not in names:
            raise InvalidInputError(f"{where}: {prefix}{key}", f"unknown key (expected one of: {', '.join(names)})")
    for name in getattr(schema, "_required", ()):
        if name not in data:
            raise InvalidInputError(f"{where}: {prefix}{name}", "missing key (required)")
    for name in names:
        if name in data:
            _check_value(hints[name], data[name], where, f"{prefix}{name}")


def _tag_name(cls) -> str:
    return cls.__name__


def _check_value(hint, value, where: str, key: str) -> None:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (Union, types.UnionType):
        options = [a for a in args if a is not type(None)]
        if len(options) < len(args):  # Optional
            if value is None:
                return
            if len(options) == 1:
                _check_value(options[0], value, where, key)
                return
        # A variant of dataclasses, chosen by tag (untagged: the first one).
        tags = {f"!{_tag_name(c)}": c for c in options}
        if not isinstance(value, dict):
            raise InvalidInputError(f"{where}: {key}", f"must be a mapping tagged with one of "
                                    f"{', '.join(tags)}", value)
        tag = value.get("_tag", f"!{_tag_name(options[0])}")
        if not isinstance(tag, str) or tag not in tags:
            raise InvalidInputError(f"{where}: {key}", f"unknown type tag (expected one of {', '.join(tags)})", tag)
        check_schema(tags[tag], value, where, f"{key}.")
        return
    if dataclasses.is_dataclass(hint):
        if isinstance(value, dict) and "_tag" in value:
            raise InvalidInputError(f"{where}: {key}", "takes no type tag (only terrain and plan do)",
                                    value["_tag"])
        check_schema(hint, value, where, f"{key}.")
    elif hint is str:
        if not isinstance(value, str):
            raise InvalidInputError(f"{where}: {key}", "must be a string", value)
    elif hint is bool:
        if not isinstance(value, bool):
            raise InvalidInputError(f"{where}: {key}", "must be true or false", value)
    elif hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InvalidInputError(f"{where}: {key}", "must be an integer", value)
    elif hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InvalidInputError(f"{where}: {key}", "must be a number", value)
        if not math.isfinite(value):
            raise InvalidInputError(f"{where}: {key}", "must be finite (no NaN or inf)", value)
        if abs(value) > 1e12:
            raise InvalidInputError(f"{where}: {key}", "must lie in [-1e12, 1e12]", value)
    elif origin is list:
        (item,) = args
        if not isinstance(value, list):
            raise InvalidInputError(f"{where}: {key}", "must be a list", value)
        if len(value) > 10 * MAX_STEPS:
            raise InvalidInputError(f"{where}: {key}", f"must have at most {10 * MAX_STEPS} items", len(value))
        for i, element in enumerate(value):
            _check_value(item, element, where, f"{key}[{i}]")
    else:  # pragma: no cover - only reached if the schema grows a new type
        raise TypeError(f"unsupported schema type {hint!r} for {key}")


def _to_data(value, hint):
    origin = typing.get_origin(hint)
    if origin in (Union, types.UnionType):
        if value is None:
            return None
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(options) == 1:
            return _to_data(value, options[0])
        return {"_tag": f"!{_tag_name(type(value))}", **_to_data(value, type(value))}
    if dataclasses.is_dataclass(hint):
        hints = typing.get_type_hints(hint)
        return {f.name: _to_data(getattr(value, f.name), hints[f.name]) for f in dataclasses.fields(hint)}
    if origin is list:
        (item,) = typing.get_args(hint)
        return [_to_data(v, item) for v in value]
    return value
