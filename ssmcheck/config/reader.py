"""Typed access to one TOML table, raising ConfigError naming the file and the key."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..errors import ConfigError


class Reader:
    """Typed access to one TOML table, raising ConfigError with file and key."""

    def __init__(self, table: Mapping[str, Any], prefix: str, file: str) -> None:
        self.table, self.prefix, self.file = table, prefix, file

    def fail(self, key: str, cause: str) -> ConfigError:
        return ConfigError(cause, file=self.file, where=f"{self.prefix}{key}")

    def check_keys(self, allowed: set[str]) -> None:
        for key in self.table:
            if key not in allowed:
                raise self.fail(key, f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def number(self, key: str, default: float | None = None, required: bool = False) -> float | None:
        if key not in self.table:
            if required:
                raise self.fail(key, "missing required value")
            return default
        value = self.table[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"expected a number, got {type(value).__name__} {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(key, "must be finite")
        return value

    def string(self, key: str, default: str | None = None, required: bool = False) -> str | None:
        if key not in self.table:
            if required:
                raise self.fail(key, "missing required value")
            return default
        value = self.table[key]
        if not isinstance(value, str) or not value:
            raise self.fail(key, f"expected a non-empty string, got {value!r}")
        return value

    def required_number(self, key: str) -> float:
        """A number that must be present."""
        value = self.number(key, required=True)
        assert value is not None  # number() raised otherwise
        return value

    def required_string(self, key: str) -> str:
        """A non-empty string that must be present."""
        value = self.string(key, required=True)
        assert value is not None  # string() raised otherwise
        return value

    def sub(self, key: str) -> Reader:
        value = self.table.get(key, {})
        if not isinstance(value, Mapping):
            raise self.fail(key, "expected a table")
        return Reader(value, f"{self.prefix}{key}.", self.file)

    def vector(self, key: str, length: int | None = None) -> tuple[float, ...] | None:
        if key not in self.table:
            return None
        value = self.table[key]
        if not isinstance(value, list) or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in value
        ):
            raise self.fail(key, f"expected a list of finite numbers, got {value!r}")
        if length is not None and len(value) != length:
            raise self.fail(key, f"expected {length} numbers, got {len(value)}")
        return tuple(float(v) for v in value)
