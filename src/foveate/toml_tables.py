"""Strict reading of TOML tables: every key is taken once with its type; leftovers are errors.

Each error names the file, the table, the key and what was expected, so a typo in a plan,
a questionnaire or a display profile never falls back silently to a default.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from foveate.errors import ConfigError

_REQUIRED = object()


def load_toml(path: Path, what: str) -> dict[str, Any]:
    """The parsed file; ``what`` names it in errors ("no such study plan file")."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what} file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the {what} file ({exc.strerror})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None


def _kind(value: Any) -> str:
    return f"{type(value).__name__} {value!r}"


class TomlTable:
    """One table being read; ``where`` is how errors name it (``plan.toml [ride]``).

    An empty ``where`` (the top level of a document whose caller names the file in its
    own errors) leaves messages unprefixed; its tables are then named ``[key]``.
    """

    def __init__(self, data: dict[str, Any], where: str = "") -> None:
        self._data = dict(data)
        self.where = where

    def error(self, message: str) -> ConfigError:
        """An error about this table, named as its other errors are."""
        return ConfigError(f"{self.where}: {message}" if self.where else message)

    def _child(self, name: str) -> str:
        return f"{self.where} {name}" if self.where else name

    def _take(self, key: str, default: Any) -> Any:
        if key not in self._data:
            if default is _REQUIRED:
                raise self.error(f"missing key '{key}'")
            return default
        return self._data.pop(key)

    def _fail(self, key: str, expected: str, value: Any) -> ConfigError:
        return self.error(f"'{key}' must be {expected}, got {_kind(value)}")

    def has(self, key: str) -> bool:
        return key in self._data

    def string(self, key: str, default: Any = _REQUIRED, empty_ok: bool = False) -> Any:
        value = self._take(key, default)
        if value is default or (empty_ok and isinstance(value, str)):
            return value
        if not (isinstance(value, str) and value.strip()):
            raise self._fail(key, "a non-empty string", value)
        return value

    def integer(self, key: str, default: Any = _REQUIRED, minimum: int | None = None) -> Any:
        value = self._take(key, default)
        if value is default:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self._fail(key, "an integer", value)
        if minimum is not None and value < minimum:
            raise self._fail(key, f"an integer >= {minimum}", value)
        return value

    def number(self, key: str, default: Any = _REQUIRED, positive: bool = False) -> Any:
        value = self._take(key, default)
        if value is default:
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self._fail(key, "a number", value)
        if not math.isfinite(value) or (positive and value <= 0):
            raise self._fail(key, "a positive number" if positive else "a finite number", value)
        return float(value)

    def boolean(self, key: str, default: Any = _REQUIRED) -> Any:
        value = self._take(key, default)
        if value is not default and not isinstance(value, bool):
            raise self._fail(key, "true or false", value)
        return value

    def integers(self, key: str, count: int, default: Any = _REQUIRED) -> Any:
        """A list of exactly ``count`` integers, as a tuple."""
        return self._list(key, count, default, "integers", lambda v: isinstance(v, int))

    def numbers(self, key: str, count: int, default: Any = _REQUIRED) -> Any:
        """A list of exactly ``count`` finite numbers, as a tuple of floats."""
        values = self._list(
            key,
            count,
            default,
            "finite numbers",
            lambda v: isinstance(v, int | float) and math.isfinite(v),
        )
        return values if values is default else tuple(float(v) for v in values)

    def _list(
        self, key: str, count: int, default: Any, kind: str, item_ok: Callable[[Any], bool]
    ) -> Any:
        value = self._take(key, default)
        if value is default:
            return value
        if not (
            isinstance(value, list)
            and len(value) == count
            and all(item_ok(v) and not isinstance(v, bool) for v in value)
        ):
            raise self._fail(key, f"a list of {count} {kind}", value)
        return tuple(value)

    def strings(self, key: str, default: Any = _REQUIRED) -> Any:
        value = self._take(key, default)
        if value is not default and not (
            isinstance(value, list) and all(isinstance(v, str) for v in value)
        ):
            raise self._fail(key, "a list of strings", value)
        return value

    def raw(self, key: str, default: Any = _REQUIRED) -> Any:
        """A value of any type, for the caller to check."""
        return self._take(key, default)

    def table(self, key: str, required: bool = False) -> TomlTable | None:
        value = self._take(key, _REQUIRED if required else None)
        if value is None:
            return None
        if not isinstance(value, dict):
            raise self._fail(key, "a table", value)
        return TomlTable(value, self._child(f"[{key}]"))

    def tables(self, key: str, required: bool = True) -> list[TomlTable]:
        """An array of tables (``[[key]]``), each named by its position."""
        value = self._take(key, _REQUIRED if required else [])
        if not (isinstance(value, list) and all(isinstance(v, dict) for v in value)):
            raise self._fail(key, f"an array of tables ([[{key}]])", value)
        return [TomlTable(v, self._child(f"[[{key}]] #{i + 1}")) for i, v in enumerate(value)]

    def finish(self) -> None:
        if self._data:
            raise self.error(f"unknown key(s) {', '.join(sorted(self._data))}")
