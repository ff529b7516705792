"""Shared pieces of the file readers: parsing, one-line errors naming the file, key and unit."""

import json
import math
import os
from pathlib import Path

from ..errors import FastrailError

EXTRA_HINT = 'pip install "fastrail[formats]"'


class MissingExtraError(FastrailError, ImportError):
    """An optional dependency of ``fastrail[formats]`` (PyYAML, pandas) is not installed."""


def one_line(text):
    return " ".join(str(text).split())


def need_yaml():
    try:
        import yaml
    except ImportError:
        raise MissingExtraError(f"reading YAML needs PyYAML: {EXTRA_HINT}") from None
    return yaml


def need_pandas():
    try:
        import pandas
    except ImportError:
        raise MissingExtraError(f"data frames need pandas: {EXTRA_HINT}") from None
    return pandas


def load_document(path):
    """The parsed content of a JSON (``.json``) or YAML (anything else) file."""
    where = os.fspath(path)
    try:
        raw = Path(where).read_bytes()
    except FileNotFoundError:
        raise FastrailError(f"no such file: {where}") from None
    except IsADirectoryError:
        raise FastrailError(f"{where} is a directory, not a file") from None
    except OSError as exc:
        raise FastrailError(f"cannot read {where}: {one_line(exc.strerror or exc)}") from None
    return parse_document(raw, where, json_file=where.lower().endswith(".json"))


def parse_document(raw, where, json_file):
    try:
        text = raw.decode("utf-8") if isinstance(raw, bytes) else str(raw)
    except UnicodeDecodeError:
        raise FastrailError(f"{where} is not a UTF-8 text file") from None
    if json_file:
        try:
            return json.loads(text, parse_constant=_no_constant)
        except FastrailError as exc:
            raise FastrailError(f"{where} is not valid JSON: {exc}") from None
        except (ValueError, RecursionError) as exc:
            raise FastrailError(f"{where} is not valid JSON: {one_line(exc)}") from None
    yaml = need_yaml()
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or exc
        at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        raise FastrailError(f"{where} is not valid YAML: {one_line(problem)}{at}") from None
    except (ValueError, TypeError, RecursionError, OverflowError) as exc:
        raise FastrailError(f"{where} is not valid YAML: {one_line(exc)}") from None


def _no_constant(name):
    raise FastrailError(f"{name} is not a number JSON allows")


class Doc:
    """Checks on the parsed content of one file; every error names the file, the key and the unit."""

    def __init__(self, where):
        self.where = str(where)

    def fail(self, key, message):
        return FastrailError(one_line(f"{self.where}: {key}: {message}" if key else f"{self.where}: {message}"))

    def table(self, obj, key, allowed=None, required=()):
        """``obj`` as a dict with string keys, refusing unknown keys and reporting missing ones."""
        if not isinstance(obj, dict):
            raise self.fail(key, f"must be a mapping of keys to values, got {_show(obj)}")
        bad = [k for k in obj if not isinstance(k, str)]
        if bad:
            raise self.fail(key, f"keys must be names, got {_show(bad[0])}")
        if allowed is not None:
            unknown = sorted(set(obj) - set(allowed))
            if unknown:
                raise self.fail(key, f"unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(sorted(allowed))}")
        missing = [k for k in required if k not in obj]
        if missing:
            raise self.fail(key, f"missing key(s) {', '.join(missing)}")
        return obj

    def array(self, obj, key, min_len=0):
        if not isinstance(obj, list):
            raise self.fail(key, f"must be a list, got {_show(obj)}")
        if len(obj) < min_len:
            raise self.fail(key, f"must hold at least {min_len} entr{'y' if min_len == 1 else 'ies'}, got {len(obj)}")
        return obj

    def row(self, obj, key, n, meaning):
        if not isinstance(obj, list) or len(obj) != n:
            raise self.fail(key, f"must be [{meaning}], got {_show(obj)}")
        return obj

    def number(self, obj, key, unit, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False):
        """``obj`` as a finite float in the range; ``unit`` is the unit the file must use."""
        if isinstance(obj, bool) or not isinstance(obj, (int, float)):
            raise self.fail(key, f"must be a number [{unit}], got {_show(obj)}")
        try:
            x = float(obj)
        except OverflowError:
            raise self.fail(key, f"must be a finite number [{unit}], got {_show(obj)}") from None
        if not math.isfinite(x):
            raise self.fail(key, f"must be a finite number [{unit}], got {x}")
        if (x <= lo if lo_open else x < lo) or (x >= hi if hi_open else x > hi):
            left, right = "(" if lo_open else "[", ")" if hi_open else "]"
            raise self.fail(key, f"= {x:g} is outside the allowed range {left}{lo:g}, {hi:g}{right} [{unit}]")
        return x

    def text(self, obj, key, choices=None):
        if not isinstance(obj, str):
            raise self.fail(key, f"must be a string, got {_show(obj)}")
        if choices is not None and obj not in choices:
            raise self.fail(key, f"must be one of {', '.join(repr(c) for c in choices)}, got {obj!r}")
        return obj

    def build(self, cls, **kw):
        """``cls(**kw)`` with its validation errors prefixed by the file name."""
        try:
            return cls(**kw)
        except FastrailError as exc:
            raise FastrailError(one_line(f"{self.where}: {exc}")) from None


def _show(obj):
    text = repr(obj)
    return text if len(text) <= 60 else text[:57] + "..."
