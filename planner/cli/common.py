"""What the ``omniplan`` sub-commands share: the argument parser that exits 2 on bad arguments, the
number-list type, and the output (text, or one JSON object with ``--json``)."""

from __future__ import annotations

import argparse
import json

from planner.io.jsonable import jsonable as _jsonable

__all__ = ["_Parser", "_UsageError", "_emit", "_floats"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # bad arguments: exit 2 with one line
        raise _UsageError(f"{self.prog}: {message}")


class _UsageError(Exception):
    pass


def _floats(text: str) -> list[float]:
    """``"7,14,28"`` -> ``[7.0, 14.0, 28.0]`` (an argparse type)."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError("expected at least one number")
    return values


def _emit(args, payload: dict, text: str):
    if getattr(args, "json", False):
        print(json.dumps(_jsonable(payload), indent=2))
    else:
        print(text)

