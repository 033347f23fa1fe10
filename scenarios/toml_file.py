"""Reading a TOML file of options: a missing file, invalid TOML and a refused key are one-line errors that start
with the path."""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from scenarios.errors import ConfigError

T = TypeVar("T")


def load_toml(path: Path | str, what: str, parse: Callable[[dict[str, Any], Path], T]) -> T:
    """``parse(document, path)`` of the TOML file at ``path``, a ``what`` (named when it does not exist).

    Raises:
        ConfigError: no such file, not valid TOML, or what ``parse`` refuses; the message starts with the path.
    """
    file = Path(path)
    if not file.is_file():
        raise ConfigError(f"--config: no such {what}: {file}")
    try:
        document = tomllib.loads(file.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise ConfigError(f"{file}: not valid TOML: {error}") from None
    try:
        return parse(document, file)
    except ConfigError as error:
        raise ConfigError(f"{file}: {error}") from None
