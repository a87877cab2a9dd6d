"""Declarative config schemas: a key's type, default, allowed values and documentation.

Every config section, friction law and initial shape declares its keys with `Key`, and
`validate_table` checks a TOML table against them. Errors are `ConfigError`s that carry the key path,
for the CLI's one-line message `error: <key>: <what is wrong and what is allowed>`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

REQUIRED = object()


class ConfigError(ValueError):
    """A config value is missing, unknown or invalid. `key` is the dotted key path (or a file)."""

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}")


_TYPE_NAMES = {float: "a number", int: "an integer", bool: "true or false", str: "a string",
               list: "an array", dict: "a table"}


@dataclass(frozen=True)
class Key:
    """One config key: its type (or types), default, check and one-line documentation."""

    kind: Any
    default: Any = REQUIRED
    doc: str = ""
    choices: tuple | None = None
    check: Callable[[Any], str | None] | None = None

    def describe_type(self) -> str:
        kinds = self.kind if isinstance(self.kind, tuple) else (self.kind,)
        return " or ".join(_TYPE_NAMES.get(k, str(k)) for k in kinds)

    def coerce(self, path: str, value: Any) -> Any:
        kinds = self.kind if isinstance(self.kind, tuple) else (self.kind,)
        for kind in kinds:
            if kind is float and isinstance(value, (int, float)) and not isinstance(value, bool):
                value = float(value)
                if not math.isfinite(value):
                    raise ConfigError(path, f"got {value!r}; must be a finite number")
                break
            if kind is int and isinstance(value, int) and not isinstance(value, bool):
                break
            if kind in (bool, str, list, dict) and isinstance(value, kind):
                break
        else:
            raise ConfigError(path, f"got {value!r} ({type(value).__name__}); must be {self.describe_type()}")
        if self.choices is not None and isinstance(value, str) and value not in self.choices:
            allowed = ", ".join(f'"{c}"' for c in self.choices)
            raise ConfigError(path, f"got {value!r}; allowed: {allowed}")
        if self.check is not None:
            problem = self.check(value)
            if problem:
                raise ConfigError(path, f"got {value!r}; {problem}")
        return value


def validate_table(path: str, table: Any, schema: dict[str, Key]) -> dict:
    """Check `table` against `schema`, fill defaults and return a new dict."""
    if not isinstance(table, dict):
        raise ConfigError(path, f"got {table!r}; must be a table")
    for key in table:
        if key not in schema:
            allowed = ", ".join(sorted(schema)) or "no keys"
            raise ConfigError(f"{path}.{key}" if path else key, f"unknown key; allowed here: {allowed}")
    out = {}
    for key, spec in schema.items():
        full = f"{path}.{key}" if path else key
        if key in table:
            out[key] = spec.coerce(full, table[key])
        elif spec.default is REQUIRED:
            raise ConfigError(full, f"missing; must be {spec.describe_type()} ({spec.doc})")
        else:
            out[key] = spec.default
    return out


# ---- reusable checks -------------------------------------------------------------------------
def positive(value) -> str | None:
    return None if value > 0 else "must be > 0"


def non_negative(value) -> str | None:
    return None if value >= 0 else "must be >= 0"


NETCDF_SUFFIXES = (".nc", ".nc4")


def netcdf_path(value) -> str | None:
    """The path of the NetCDF file a run writes: empty (no file) or ending in .nc / .nc4 (a run with
    `--output x.txt` would otherwise write NetCDF under a name that says it is something else)."""
    if value == "" or Path(str(value)).suffix.lower() in NETCDF_SUFFIXES:
        return None
    return "must end in " + " or ".join(NETCDF_SUFFIXES) + " (the run writes one NetCDF file)"


def open_interval(low: float, high: float) -> Callable[[Any], str | None]:
    def check(value):
        return None if low < value < high else f"must lie in ({low:g}, {high:g})"
    return check


def closed_interval(low: float, high: float) -> Callable[[Any], str | None]:
    def check(value):
        return None if low <= value <= high else f"must lie in [{low:g}, {high:g}]"
    return check


def one_of(*allowed) -> Callable[[Any], str | None]:
    def check(value):
        return None if value in allowed else "allowed: " + ", ".join(repr(a) for a in allowed)
    return check


def read_toml(path) -> dict:
    """The table of a TOML file, or ConfigError naming the file: missing, not valid TOML, or not UTF-8 text."""
    import tomllib
    from pathlib import Path

    path = Path(path)
    if not path.is_file():
        raise ConfigError(str(path), "file not found")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), f"not valid TOML ({exc})") from None
    except UnicodeDecodeError:
        raise ConfigError(str(path), "not a UTF-8 text file") from None


def same_value(a: Any, b: Any) -> bool:
    """a and b are the same config value: equal and of one type (NaN equals NaN)."""
    try:
        return type(a) is type(b) and (a == b or (isinstance(a, float) and a != a and b != b))
    except Exception:  # noqa: BLE001 - values that cannot be compared are not the same
        return False


def prune_filled(table: dict, schema: dict[str, Key], union: dict[str, Key]) -> dict:
    """`table` without the values a validator filled in: keys that `schema` (one dimension's) does not know
    but whose value is the default of `union` (the schema of every dimension), and keys at their own default.
    What is left is what the user gave, so that an unknown key is still an error."""
    out = {}
    for key, value in table.items():
        if key not in schema and key in union and same_value(value, union[key].default):
            continue
        if key in schema and same_value(value, schema[key].default):
            continue
        out[key] = value
    return out


def scene_dimension(cfg) -> int:
    """[scene] dimension of a config mapping (default 1), or ConfigError unless it is 1 or 2."""
    dimension = int((cfg.get("scene", {}) or {}).get("dimension", 1))
    if dimension not in (1, 2):
        raise ConfigError("scene.dimension", "must be 1 or 2")
    return dimension
