"""Configuration as a validated schema.

Every YAML file of the project (vehicles, scenarios, planner, onboard, bridge) loads into a frozen
pydantic model derived from :class:`StrictModel`. Unknown keys are refused with a message that names
the legal keys and the closest match, so a misspelled weight never silently falls back to a default.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError, model_validator


class ConfigError(ValueError):
    """A configuration file or mapping is invalid; the message says where and why."""


class StrictModel(BaseModel):
    """Frozen model that rejects unknown keys, listing the legal ones."""

    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=True)

    @model_validator(mode="before")
    @classmethod
    def _reject_unknown_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            legal = set(cls.model_fields)
            aliases = {f.alias for f in cls.model_fields.values() if f.alias}
            unknown = [k for k in data if k not in legal and k not in aliases]
            if unknown:
                parts = []
                for key in unknown:
                    close = difflib.get_close_matches(str(key), sorted(legal), n=1)
                    hint = f" (did you mean '{close[0]}'?)" if close else ""
                    parts.append(f"'{key}'{hint}")
                raise ValueError(
                    f"unknown key(s) {', '.join(parts)} for {cls.__name__}; "
                    f"legal keys: {', '.join(sorted(legal))}"
                )
        return data


M = TypeVar("M", bound=BaseModel)


def load_model(model: type[M], data: Any, source: str = "<mapping>") -> M:
    """Validate ``data`` into ``model``; raise :class:`ConfigError` naming ``source`` on failure."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        lines = []
        for err in exc.errors():
            loc = ".".join(str(p) for p in err["loc"]) or "<root>"
            msg = err["msg"].removeprefix("Value error, ")
            lines.append(f"  {loc}: {msg}")
        raise ConfigError(f"invalid {model.__name__} in {source}:\n" + "\n".join(lines)) from None


def load_yaml(model: type[M], path: str | Path) -> M:
    """Read a YAML file and validate it into ``model``."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot read {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path} is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path} is not valid YAML: {exc}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    return load_model(model, data, str(path))


REPO_ROOT = Path(__file__).resolve().parent.parent
CONFIG_DIR = REPO_ROOT / "configs"
