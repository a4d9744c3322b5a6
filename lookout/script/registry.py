"""Discovery of behavior and cue kinds: every module of a package that exposes one model class."""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Iterable
from typing import TypeVar

from lookout.errors import ConfigError
from lookout.script.fields import ScriptPart

T = TypeVar("T", bound=ScriptPart)


def discover(package: str, path: Iterable[str], attribute: str, base: type[T]) -> dict[str, type[T]]:
    """Each public module's `attribute` (a subclass of `base`), keyed by its `type` tag, in tag order."""
    found: dict[str, type[T]] = {}
    for info in pkgutil.iter_modules(list(path)):
        if info.name.startswith("_") or info.name == "base":
            continue
        module = importlib.import_module(f"{package}.{info.name}")
        model = getattr(module, attribute, None)
        if not (isinstance(model, type) and issubclass(model, base)):
            raise ConfigError(f"{module.__name__} has no {attribute} subclass of {base.__name__}")
        tag = model.model_fields["type"].default
        if not isinstance(tag, str) or tag in found:
            raise ConfigError(f"{module.__name__}: {attribute} needs a unique `type` default, got {tag!r}")
        found[tag] = model
    return dict(sorted(found.items()))
