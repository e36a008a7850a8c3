"""The strict check of untyped YAML data (``yaml_load``) against a dataclass schema, before
``yaml_load_typed`` fills it: known keys (and the required ones), values of the right
types, numbers finite, a variant chosen by its tag; the messages name the key path
(``"<where>: left_foot.contact_points[2]"``). The scenario files, the PIP scenario files
and the robot configs use it.

Rules beyond a field's type are the field's own (:class:`YamlRules` in its metadata,
``field(metadata=yaml_rules(allow_inf=True))``): a number that may be infinite, a list of a
fixed length, another magnitude cap. :func:`mirror` makes the YAML schema of a dataclass
(its fields with YAML types, its defaults, such rules)."""

import dataclasses
import functools
import math
import types
import typing
from dataclasses import dataclass, field
from typing import Union

from dcm_drake.errors import InvalidInputError

FLOAT_CAP = 1e12
"""A number's magnitude cap (a field's :attr:`YamlRules.max_abs` sets another)."""


@dataclass(frozen=True)
class YamlRules:
    """What one field's YAML value must satisfy beyond its type: ``allow_inf`` (a number may
    be +/-inf, e.g. "once per step"), ``length`` (a list of exactly this many items: a
    fixed-size tuple), ``max_abs`` (a number's magnitude cap; ``None``: ``FLOAT_CAP`` for
    floats, none for integers)."""

    allow_inf: bool = False
    length: int | None = None
    max_abs: float | None = None


DEFAULT_RULES = YamlRules()
_RULES = "yaml_rules"


def yaml_rules(**rules) -> dict:
    """Field metadata that carries :class:`YamlRules` (``field(metadata=yaml_rules(...))``)."""
    return {_RULES: YamlRules(**rules)}


def field_rules(f: dataclasses.Field) -> YamlRules:
    return f.metadata.get(_RULES, DEFAULT_RULES)


def check_schema(schema, data, where: str, prefix: str = "", *, require_all: bool = False,
                 max_items: int | None = None) -> None:
    """Check untyped ``data`` against dataclass ``schema``: a mapping with known keys (and
    the required ones: every field with ``require_all``, else those a schema lists in
    ``_required``), values of the right types (``str``, ``bool``, ``int``, ``float``,
    dataclasses, ``list``, ``dict[str, ...]``, optionals, unions of dataclasses chosen by
    tag), numbers finite, lists of at most ``max_items`` items (``None``: any length).
    Raises :class:`InvalidInputError`."""
    label = prefix.rstrip(".") or "<top level>"
    names = [f.name for f in dataclasses.fields(schema)]
    if not isinstance(data, dict):
        raise InvalidInputError(f"{where}: {label}", f"must be a mapping (keys: {', '.join(names)})", data)
    hints = typing.get_type_hints(schema)
    rules = {f.name: field_rules(f) for f in dataclasses.fields(schema)}
    for key in data:
        if key == "_tag":
            continue
        if not isinstance(key, str) or key not in names:
            raise InvalidInputError(f"{where}: {prefix}{key}", f"unknown key (expected one of: {', '.join(names)})")
    for name in names if require_all else getattr(schema, "_required", ()):
        if name not in data:
            raise InvalidInputError(f"{where}: {prefix}{name}", "missing key (required)")
    for name in names:
        if name in data:
            _check_value(hints[name], data[name], where, f"{prefix}{name}", require_all, max_items, rules[name])


def _tag_name(cls) -> str:
    return cls.__name__


def _check_value(hint, value, where: str, key: str, require_all: bool, max_items: int | None,
                 rules: YamlRules = DEFAULT_RULES) -> None:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (Union, types.UnionType):
        options = [a for a in args if a is not type(None)]
        if len(options) < len(args):  # Optional
            if value is None:
                return
            if len(options) == 1:
                _check_value(options[0], value, where, key, require_all, max_items, rules)
                return
        # A variant of dataclasses, chosen by tag (untagged: the first one).
        tags = {f"!{_tag_name(c)}": c for c in options}
        if not isinstance(value, dict):
            raise InvalidInputError(f"{where}: {key}", f"must be a mapping tagged with one of "
                                    f"{', '.join(tags)}", value)
        tag = value.get("_tag", f"!{_tag_name(options[0])}")
        if not isinstance(tag, str) or tag not in tags:
            raise InvalidInputError(f"{where}: {key}", f"unknown type tag (expected one of {', '.join(tags)})", tag)
        check_schema(tags[tag], value, where, f"{key}.", require_all=require_all, max_items=max_items)
        return
    if dataclasses.is_dataclass(hint):
        if isinstance(value, dict) and "_tag" in value:
            raise InvalidInputError(f"{where}: {key}", "takes no type tag (only a choice of variants does)",
                                    value["_tag"])
        check_schema(hint, value, where, f"{key}.", require_all=require_all, max_items=max_items)
    elif hint is str:
        if not isinstance(value, str):
            raise InvalidInputError(f"{where}: {key}", "must be a string", value)
    elif hint is bool:
        if not isinstance(value, bool):
            raise InvalidInputError(f"{where}: {key}", "must be true or false", value)
    elif hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InvalidInputError(f"{where}: {key}", "must be an integer", value)
        _check_magnitude(value, rules.max_abs, where, key)
    elif hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InvalidInputError(f"{where}: {key}", "must be a number", value)
        if not (math.isfinite(value) or (rules.allow_inf and math.isinf(value))):
            raise InvalidInputError(f"{where}: {key}", "must not be NaN" if rules.allow_inf
                                    else "must be finite (no NaN or inf)", value)
        if math.isfinite(value):
            _check_magnitude(value, FLOAT_CAP if rules.max_abs is None else rules.max_abs, where, key)
    elif origin is list:
        (item,) = args
        if not isinstance(value, list):
            raise InvalidInputError(f"{where}: {key}", "must be a list", value)
        if rules.length is not None and len(value) != rules.length:
            raise InvalidInputError(f"{where}: {key}", f"must have {rules.length} items", value)
        if max_items is not None and len(value) > max_items:
            raise InvalidInputError(f"{where}: {key}", f"must have at most {max_items} items", len(value))
        item_rules = dataclasses.replace(rules, length=None)
        for i, element in enumerate(value):
            _check_value(item, element, where, f"{key}[{i}]", require_all, max_items, item_rules)
    elif origin is dict:
        key_type, item = typing.get_args(hint)
        if not isinstance(value, dict):
            raise InvalidInputError(f"{where}: {key}", "must be a mapping", value)
        for name, element in value.items():
            if not isinstance(name, key_type):
                raise InvalidInputError(f"{where}: {key}", "keys must be strings", name)
            _check_value(item, element, where, f"{key}.{name}", require_all, max_items, rules)
    else:  # pragma: no cover - only reached if the schema grows a new type
        raise TypeError(f"unsupported schema type {hint!r} for {key}")


def _check_magnitude(value, cap: float | None, where: str, key: str) -> None:
    if cap is not None and abs(value) > cap:
        bound = f"{cap:g}".replace("e+0", "e").replace("e+", "e")  # 1e12, 1e6
        raise InvalidInputError(f"{where}: {key}", f"must lie in [-{bound}, {bound}]", value)


# ---- YAML schemas made from dataclasses --------------------------------------------------
def _yaml_type(hint) -> tuple[object, dict]:
    """The type ``yaml_load_typed`` fills for a field of type ``hint`` (a tuple is a list), and
    the rules that type implies (a fixed-size tuple: its length)."""
    if typing.get_origin(hint) is tuple:
        args = typing.get_args(hint)
        (item,) = {a for a in args if a is not Ellipsis}
        return list[item], ({} if Ellipsis in args else {"length": len(args)})
    return hint, {}


def mirror(source, name: str, doc: str, *, names=None, exclude=(), first=(), defaults=None, hints=None,
           rules=None, module: str | None = None):
    """A plain (non-frozen, real type hints) dataclass with the fields of the dataclass
    ``source`` (those in ``names`` if given, none of ``exclude``), their types as YAML
    types and their defaults: the YAML section stays in step with ``source``. ``first``:
    ``(name, type, field)`` of fields of its own, before those. ``hints``: ``{name: type}``
    a field takes in YAML instead of its own; ``rules``: ``{name: {YamlRules field: value}}``;
    ``module``: the class's ``__module__``."""
    source_hints = typing.get_type_hints(source)
    fields = list(first)
    for f in dataclasses.fields(source):
        if not f.init or f.name in exclude or (names is not None and f.name not in names):
            continue
        hint, implied = _yaml_type((hints or {}).get(f.name, source_hints[f.name]))
        metadata = yaml_rules(**implied, **(rules or {}).get(f.name, {}))
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        default = (defaults or {}).get(f.name, default)
        if hint is float:
            default = float(default)
        if isinstance(default, (list, tuple)):
            fields.append((f.name, hint, field(default_factory=functools.partial(list, default), metadata=metadata)))
        else:
            fields.append((f.name, hint, field(default=default, metadata=metadata)))
    missing = (set(names or ()) | set(hints or ()) | set(rules or ())) - {f[0] for f in fields}
    if missing:  # pragma: no cover - a renamed field of the source
        raise TypeError(f"{source.__name__} has no fields {sorted(missing)}")
    cls = dataclasses.make_dataclass(name, fields)
    if module is not None:
        cls.__module__ = module
    cls.__doc__ = f"{doc} (:class:`{source.__module__}.{source.__name__}`; defaults from it)."
    cls._source = source
    return cls


def source_fields(section) -> dict:
    """The values of a :func:`mirror` section that are fields of its source, as the source
    takes them (lists as tuples): ``section._source(**source_fields(section))``."""
    names = {f.name for f in dataclasses.fields(section._source)}
    return {k: tuple(v) if isinstance(v, list) else v for k, v in dataclasses.asdict(section).items() if k in names}
