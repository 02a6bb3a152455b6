"""Where deltagen's data lives: robot presets, templates and the emitted kernels.

Two layouts are supported, and nothing else is looked at:

* an installed wheel carries the data inside the package, as
  ``deltagen/data/robots``, ``deltagen/data/templates`` and
  ``deltagen/data/generated`` (pyproject.toml maps the repository's folders
  there when the wheel is built);
* a source checkout (an editable install, or the tests run from the clone)
  has no ``deltagen/data`` and uses the repository's ``robots/``,
  ``templates/`` and ``generated/`` directly, so ``make generate`` keeps
  rewriting the checked-in ``generated/``.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
#: The data folder of an installed wheel; absent in a source checkout.
PACKAGED_DATA_DIR = PACKAGE_DIR / "data"
#: The repository root when this package is ``<repo>/generator/deltagen``.
SOURCE_ROOT = PACKAGE_DIR.parents[1]


def is_source_checkout() -> bool:
    """True when this package runs from a clone (generator/deltagen next to robots/)."""
    return (not PACKAGED_DATA_DIR.is_dir()
            and (SOURCE_ROOT / "pyproject.toml").is_file()
            and (SOURCE_ROOT / "generator" / "deltagen") == PACKAGE_DIR)


def _data_dir(name: str) -> Path:
    return SOURCE_ROOT / name if is_source_checkout() else PACKAGED_DATA_DIR / name


def presets_dir() -> Path:
    """Folder of the robot presets (``*.toml``)."""
    return _data_dir("robots")


def templates_dir() -> Path:
    """Folder of the Jinja2 templates of the emitters."""
    return _data_dir("templates")


def generated_dir() -> Path:
    """Folder of the emitted kernels: ``c/``, ``python/``, ``fuzz/``, ``manifest.json``."""
    return _data_dir("generated")


def repository_dir() -> Path | None:
    """The clone this package runs from, or None for an installed wheel."""
    return SOURCE_ROOT if is_source_checkout() else None
