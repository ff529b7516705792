"""Reading TOML input files with errors that name the file, the table and the key."""

import sys

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .errors import FastrailError
from .validation import known_keys


def load_toml(path):
    try:
        with open(path, "rb") as fh:
            text = fh.read().decode("utf-8-sig")  # a byte-order mark (some Windows editors) is not TOML
        return tomllib.loads(text)
    except FileNotFoundError:
        raise FastrailError(f"no such file: {path}") from None
    except IsADirectoryError:
        raise FastrailError(f"{path} is a directory, not a TOML file") from None
    except OSError as exc:
        raise FastrailError(f"cannot read {path}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise FastrailError(f"{path} is not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise FastrailError(f"{path} is not a UTF-8 text file") from None


def split_table(doc, name, where, allowed, required=False):
    """The table ``[name]`` of ``doc`` as a dict, refusing unknown keys."""
    table = doc.get(name)
    if table is None:
        if required:
            raise FastrailError(f"{where}: the table [{name}] is missing")
        return {}
    if not isinstance(table, dict):
        raise FastrailError(f"{where}: {name} must be a table [{name}]")
    known_keys(f"{where} [{name}]", table, allowed)
    return dict(table)
