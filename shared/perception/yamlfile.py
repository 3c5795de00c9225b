"""Reading the perception's YAML (or JSON) configuration files, with one-line errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from .errors import PerceptionError


def read_yaml(path: str | Path) -> Any:
    """The document in ``path``; a missing file or bad YAML raises :class:`PerceptionError`
    naming the file (and the line, where YAML knows it)."""
    source = str(path)
    try:
        return yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise PerceptionError(source, "file", exc.strerror or "cannot be read") from exc
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "file"
        problem = getattr(exc, "problem", None) or "not valid YAML"
        raise PerceptionError(source, where, f"not valid YAML: {problem}") from exc
