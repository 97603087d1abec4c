"""Reading a YAML file strictly: one document of plain data, every failure a ProblemFileError.

* A key given twice in one mapping is an error (PyYAML would silently keep the last).
* ``1e-3`` (an exponent without a dot) is a number, as in YAML 1.2 (PyYAML's YAML 1.1 reads a
  string, which the strict schema would then reject as "not a number").
* A missing file, a folder, a file that is not UTF-8, a syntax error (with its line and column),
  a scalar PyYAML cannot construct (an escape beyond U+10FFFF, a date such as ``2020-13-45``) or a
  document nested too deeply become :class:`~planner.errors.ProblemFileError` with an
  empty key path.
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from planner.errors import ProblemFileError

__all__ = ["read_yaml"]


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key given twice in one mapping (PyYAML keeps the last)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=deep)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:  # unhashable: the base class reports it
                    continue
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark,
                        f"duplicate key {key!r} (each key may appear once per mapping)", key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"))


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ProblemFileError(str(path), "", "file not found") from None
    except IsADirectoryError:
        raise ProblemFileError(str(path), "", "is a folder, expected a YAML file") from None
    except UnicodeDecodeError as exc:
        raise ProblemFileError(str(path), "", f"not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    except (OSError, ValueError) as exc:
        raise ProblemFileError(str(path), "", f"cannot read: {getattr(exc, 'strerror', None) or exc}") from None


def read_yaml(path) -> object:
    """The parsed content of a YAML file.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    object
        Plain data: ``dict``, ``list``, scalars, or ``None`` for an empty file.

    Raises
    ------
    ProblemFileError
        The file cannot be read, is not UTF-8, or is not valid YAML (``field`` is ``""``).
    """
    path = Path(path)
    return parse_yaml(_read_text(path), path)


def parse_yaml(text: str, path) -> object:
    """The parsed content of YAML ``text``, as :func:`read_yaml` reads a file (duplicate keys refused).

    Parameters
    ----------
    text : str
        The YAML (JSON is YAML too).
    path : str or Path
        The name the errors give the text (a file name, or what a browser called it).

    Raises
    ------
    ProblemFileError
        ``text`` is not valid YAML (``field`` is ``""``).
    """
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        kind = "YAML error" if "duplicate key" in problem else "YAML syntax error"
        raise ProblemFileError(str(path), "", f"{kind} at {where}{problem}") from None
    except RecursionError:
        raise ProblemFileError(str(path), "", "YAML nested too deeply") from None
    except (ValueError, OverflowError) as exc:  # PyYAML's scalar constructors: "\U00110000", 2020-13-45
        raise ProblemFileError(str(path), "", f"YAML error: a value cannot be read ({exc})") from None
