"""Validating parsed YAML against a pydantic schema, one readable error per file.

:func:`validate` turns pydantic's :class:`~pydantic.ValidationError` (a list of errors with
locations that mix real keys and the names of union members and validators) into one
:class:`~planner.errors.ProblemFileError`: the file, the dotted key path as the user wrote it
(``planner.margins.voltage``, ``wheels[2].distance``), the reason (what was expected, what was
found, the field's meaning and unit) and, for an unknown key, the closest allowed key.

A schema's own cross-field checks raise :class:`KeyPathError` to name the key they concern.
"""

from __future__ import annotations

import difflib
import typing
from pathlib import Path

from pydantic import BaseModel, ValidationError

from planner.errors import ProblemFileError

__all__ = ["KeyPathError", "dotted", "validate"]


class KeyPathError(ValueError):
    """A schema validator's error located at a key path below the model it validates.

    Parameters
    ----------
    loc : str or tuple of (str or int)
        The key path relative to the model (``"start.phi"``, ``("wheels", 2, "distance")``).
    message : str
        The reason.
    """

    def __init__(self, loc, message: str):
        super().__init__(message)
        self.loc = tuple(loc.split(".")) if isinstance(loc, str) else tuple(loc)
        self.message = message


def dotted(loc: tuple) -> str:
    """A key path as written in the file: ``("wheels", 2, "distance")`` -> ``wheels[2].distance``."""
    s = ""
    for p in loc:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else str(p))
    return s


# --------------------------------------------------------------------------- the schema at a path


def _submodel(ann) -> type[BaseModel] | None:
    """The pydantic model in an annotation (``X`` or ``X | None``), else ``None``."""
    for cand in (ann, *typing.get_args(ann)):
        if isinstance(cand, type) and issubclass(cand, BaseModel):
            return cand
    return None


def _element(ann):
    """The item annotation of a list or tuple annotation (also inside ``| None``), else ``None``."""
    for cand in (ann, *typing.get_args(ann)):
        if typing.get_origin(cand) in (list, tuple) and typing.get_args(cand):
            return typing.get_args(cand)[0]
    return None


def _walk(model: type[BaseModel], loc: tuple):
    """``(annotation, FieldInfo or None)`` at the cleaned key path ``loc``; ``(None, None)`` off the schema."""
    ann, info = model, None
    for key in loc:
        if isinstance(key, int):
            ann, info = _element(ann), None
        else:
            cls = _submodel(ann)
            if cls is None or key not in cls.model_fields:
                return None, None
            info = cls.model_fields[key]
            ann = info.annotation
        if ann is None:
            return None, None
    return ann, info


def _fields_at(model: type[BaseModel], loc: tuple) -> list[str]:
    """Field names allowed in the mapping at ``loc``."""
    cls = _submodel(_walk(model, loc)[0])
    return list(cls.model_fields) if cls is not None else []


def _description(model: type[BaseModel], loc: tuple) -> str:
    """The schema's description (meaning and unit) of the field at ``loc``, or ``""``."""
    info = _walk(model, loc)[1]
    return (info.description or "") if info is not None else ""


# -------------------------------------------------------------------------- pydantic errors


def _data_loc(data: object, loc: tuple, keep_last: bool) -> tuple:
    """The part of a pydantic error location that are real keys of ``data``.

    Pydantic inserts the names of union members and validators (``float``, ``list[float]``,
    ``literal['free']``, ``function-after[...]``) into its locations; they are dropped by walking
    the data. ``keep_last`` keeps a final key absent from the data (a missing field).
    """
    out, cur = [], data
    for i, key in enumerate(loc):
        if isinstance(cur, dict) and key in cur:
            out.append(key)
            cur = cur[key]
        elif isinstance(cur, (list, tuple)) and isinstance(key, int) and 0 <= key < len(cur):
            out.append(key)
            cur = cur[key]
        elif keep_last and i == len(loc) - 1:
            out.append(key)
        # else: a union member's or validator's name; the data stays where it is
    return tuple(out)


def _describe(value: object) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, bool):
        return f"the boolean {value!r}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _message(err: dict) -> str:
    """Pydantic's message, without its ``Value error, `` prefix."""
    return err["msg"].removeprefix("Value error, ")


def _value_reason(model: type[BaseModel], loc: tuple, errs: list) -> str:
    """The reason for a wrong value: the union branches' messages, what was found, what it means."""
    msgs = []
    for e in errs:
        if _message(e) not in msgs:
            msgs.append(_message(e))
    reason = msgs[0] if len(msgs) == 1 else \
        "expected one of: " + "; ".join(m.removeprefix("Input should be ") for m in msgs)
    err = errs[0]
    if "input" in err and not isinstance(err["input"], dict):
        reason += f" (got {_describe(err['input'])})"
    description = _description(model, loc)
    if description and loc:
        reason += f"; {loc[-1]} is {description}"
    return reason


def _reason(model: type[BaseModel], loc: tuple, errs: list) -> str:
    """The reason of one group of errors (same key path) at ``loc``."""
    err = errs[0]
    kind = err["type"]
    if kind == "extra_forbidden":
        allowed = _fields_at(model, loc[:-1])
        hint = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        return "unknown key" + (f"; did you mean '{hint[0]}'?" if hint else
                                f"; allowed keys: {', '.join(allowed)}" if allowed else "")
    if kind == "missing" and isinstance(loc[-1], int):
        return f"too few items: item [{loc[-1]}] is missing"
    if kind == "missing":
        description = _description(model, loc)
        return "required field is missing" + (f" (expected {description})" if description else "")
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        allowed = _fields_at(model, loc)
        return f"expected a mapping of keys, got {_describe(err.get('input'))}" + (
            f" (keys: {', '.join(allowed)})" if allowed else "")
    if kind == "invalid_key":
        return f"keys must be strings, got {_describe(err.get('input'))}"
    return _value_reason(model, loc, errs)


def _first_error(path: Path, model: type[BaseModel], exc: ValidationError, data: object) -> ProblemFileError:
    """The most telling of pydantic's errors, as a :class:`ProblemFileError`."""
    groups: dict = {}  # the branches of a union (same key path) form one group
    for err in exc.errors():
        keep_last = err["type"] in ("missing", "extra_forbidden")
        groups.setdefault(_data_loc(data, tuple(err["loc"]), keep_last), []).append(err)
    # an unknown key usually explains a 'missing' one (a typo): report it first; a union branch
    # rejecting a whole list or mapping is less telling than the error inside it
    items = sorted(groups.items(), key=lambda kv: (kv[1][0]["type"] != "extra_forbidden",
                                                   isinstance(kv[1][0].get("input"), (list, dict))
                                                   and kv[1][0]["type"] != "missing"))
    loc, errs = items[0]
    located = errs[0].get("ctx", {}).get("error")
    if isinstance(located, KeyPathError):  # a schema validator naming its key
        loc, reason = loc + located.loc, located.message
    else:
        reason = _reason(model, loc, errs)
    if len(items) > 1:
        reason += f" [and {len(items) - 1} more error(s)]"
    return ProblemFileError(str(path), dotted(loc), reason)


def validate(path, model: type[BaseModel], data: object) -> BaseModel:
    """Validate parsed YAML against a schema.

    Parameters
    ----------
    path : str or Path
        The file the data came from (named in the error).
    model : type of pydantic.BaseModel
        The schema of the whole file.
    data : object
        The parsed YAML (:func:`planner.problem.yaml_read.read_yaml`).

    Returns
    -------
    pydantic.BaseModel
        The validated ``model`` instance.

    Raises
    ------
    ProblemFileError
        The first (most telling) error: file, key path, reason.
    """
    keys = ", ".join(model.model_fields)
    if data is None:
        raise ProblemFileError(str(path), "", f"the file is empty; expected a mapping with keys {keys}")
    if not isinstance(data, dict):
        raise ProblemFileError(str(path), "", f"expected a mapping of keys at the top level ({keys}), "
                                              f"got {_describe(data)}")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise _first_error(Path(path), model, exc, data) from None


def validate_entry(key: str, index: int, model: type[BaseModel], item, expected: str) -> BaseModel:
    """One entry of a list given in Python (a re-planner update's ``obstacles=`` or ``waypoints=``),
    validated against the schema of that list's items in a problem file.

    Parameters
    ----------
    key : str
        The list's name (``"obstacles"``).
    index : int
        The entry's place in it.
    model : type of pydantic.BaseModel
        The item schema (``ObstacleSpec``, ``WaypointSpec``).
    item : object
        The entry (a mapping).
    expected : str
        What an entry should be, for the message when it is not a mapping.

    Raises
    ------
    ValueError
        Naming ``key[index]`` and the key inside it: ``waypoints[1].tolerance: ...``.
    """
    from collections.abc import Mapping

    if not isinstance(item, Mapping):
        raise ValueError(f"{key}[{index}]: expected {expected}, got {type(item).__name__}")
    try:
        return validate(f"{key}[{index}]", model, dict(item))
    except ProblemFileError as exc:
        raise ValueError(f"{key}[{index}].{exc.field}: {exc.reason}" if exc.field else
                         f"{key}[{index}]: {exc.reason}") from None
