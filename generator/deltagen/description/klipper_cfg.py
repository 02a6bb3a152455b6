"""Reading a Klipper printer configuration the way Klipper reads it (no Klipper needed).

The rules, from Klipper's configuration reference and its reader:

* sections ``[name]``, options ``key: value`` or ``key = value``; option names
  are case-insensitive, section names are not; an indented line continues the
  value above it;
* ``#`` starts a comment anywhere on a line; ``;`` starts one at the start of a
  line or after white space;
* ``[include PATTERN]`` reads the files matching PATTERN (a glob, relative to the
  including file's folder, in sorted order) at that point; a pattern without
  wildcards that matches nothing is an error, and so is a file that includes
  itself (directly or not);
* a later value of an option overrides an earlier one, in the order the lines
  are read (includes included);
* the block after the SAVE_CONFIG header at the end of the main file (its lines
  start with ``#*# ``) holds the values written by calibration (SAVE_CONFIG);
  they override the values of the rest of the configuration.  Includes are not
  followed inside that block.  Klipper ignores a damaged block with a warning
  (a ``#*# `` line before the header, a second header, or a line after it that
  does not start with ``#*# ``); here that is an error, since the printer would
  run on values other than those the file seems to hold.

``read_config(path)`` returns every section's options with the place each value
came from, so that an error about a value can name its file.
"""

from __future__ import annotations

import configparser
import glob
import os
from dataclasses import dataclass
from pathlib import Path

#: The line Klipper's SAVE_CONFIG writes above the calibrated values.
SAVE_CONFIG_HEADER = ("\n#*# <---------------------- SAVE_CONFIG ---------------------->\n"
                      "#*# DO NOT EDIT THIS BLOCK OR BELOW. The contents are auto-generated.\n"
                      "#*#\n")
SAVE_CONFIG_PREFIX = "#*# "


class KlipperConfigError(ValueError):
    """A Klipper configuration that cannot be read, or whose values the converter
    refuses; the message names the file, the section, the option and the value."""


@dataclass(frozen=True)
class Value:
    """One option's value as Klipper would see it: the text and where it was read."""

    text: str
    origin: str


#: section -> option (lower case) -> Value
Sections = dict[str, dict[str, Value]]


def _read_text(path: Path, included_from: str | None = None) -> str:
    try:
        return path.read_text(encoding="utf-8").replace("\r\n", "\n")
    except UnicodeDecodeError as exc:
        raise KlipperConfigError(f"{path}: not UTF-8 text ({exc.reason} at byte "
                                 f"{exc.start})") from None
    except OSError as exc:
        where = f" (included from {included_from})" if included_from else ""
        raise KlipperConfigError(f"cannot read Klipper configuration {path}{where}: "
                                 f"{exc.strerror or exc}") from None


def split_save_config(text: str, name: str) -> tuple[str, str]:
    """(regular part, SAVE_CONFIG part with the ``#*# `` prefixes removed) of the
    main file's ``text``; the second is "" without a SAVE_CONFIG block.
    KlipperConfigError for a damaged block (Klipper would ignore it)."""
    pos = text.find(SAVE_CONFIG_HEADER)
    regular, saved = (text, "") if pos < 0 else (text[:pos], text[pos + len(SAVE_CONFIG_HEADER):])
    if "\n" + SAVE_CONFIG_PREFIX in regular:
        line = regular.split("\n" + SAVE_CONFIG_PREFIX)[0].count("\n") + 2
        raise KlipperConfigError(
            f"{name}, line {line}: a '#*# ' line outside the SAVE_CONFIG block (or its "
            "header damaged): Klipper ignores the whole block then, so the values the "
            "printer uses are unclear; repair the file")
    if SAVE_CONFIG_HEADER in saved:
        raise KlipperConfigError(f"{name}: two SAVE_CONFIG headers; Klipper ignores both blocks "
                                 "then; repair the file")
    out = []
    first = pos + len(SAVE_CONFIG_HEADER) + len(saved) - len(saved.lstrip())
    start = text.count("\n", 0, first) + 1
    for k, line in enumerate(saved.strip().split("\n") if saved.strip() else []):
        if not line.startswith("#*#") or (len(line) >= 4 and not line.startswith("#*# ")):
            raise KlipperConfigError(
                f"{name}, line {start + k}: {line!r} after the SAVE_CONFIG header does not "
                "start with '#*# ': Klipper ignores the whole block then; repair the file")
        out.append(line[4:])
    return regular, "\n".join(out)


def _strip_comments(lines: list[str]) -> list[str]:
    """Each line cut at its first '#' (Klipper does so before parsing)."""
    return [line.split("#", 1)[0] for line in lines]


def _parse_chunk(lines: list[str], origin: str, into: Sections) -> None:
    """Parse lines without includes and lay their options over ``into``."""
    text = "\n".join(lines)
    if not text.strip():
        return
    parser = configparser.RawConfigParser(strict=False, inline_comment_prefixes=(";", "#"),
                                          interpolation=None)
    try:
        parser.read_string(text, source=origin)
    except configparser.Error as exc:
        raise KlipperConfigError(f"{origin}: not a Klipper configuration: "
                                 f"{' '.join(str(exc).split())}") from None
    for section in parser.sections():
        options = into.setdefault(section, {})
        for option, value in parser.items(section):
            options[option] = Value(value.strip(), origin)


def _header(line: str) -> str | None:
    match = configparser.RawConfigParser.SECTCRE.match(line)
    return match.group("header") if match else None


def _parse_file(path: Path, text: str, into: Sections, visiting: tuple[Path, ...]) -> None:
    """Parse ``text`` (the file ``path``), following its includes in place."""
    resolved = path.resolve()
    if resolved in visiting:
        chain = " -> ".join(str(p) for p in (*visiting, resolved))
        raise KlipperConfigError(f"recursive include of {path}: {chain}")
    chunk: list[str] = []
    for line in _strip_comments(text.split("\n")):
        header = _header(line)
        if header is not None and header.startswith("include "):
            _parse_chunk(chunk, str(path), into)
            chunk = []
            for included in _include_targets(path, header[len("include "):].strip()):
                _parse_file(included, _read_text(included, str(path)), into,
                            (*visiting, resolved))
        else:
            chunk.append(line)
    _parse_chunk(chunk, str(path), into)


def _include_targets(path: Path, pattern: str) -> list[Path]:
    """The files of ``[include pattern]`` in ``path``: a glob relative to its folder."""
    full = os.path.join(str(path.parent), pattern)
    found = sorted(glob.glob(full))
    if not found and not glob.has_magic(full):
        raise KlipperConfigError(f"{path}: [include {pattern}]: file {full} does not exist")
    return [Path(f) for f in found]


def read_config(path: str | Path) -> Sections:
    """Every section's options of the Klipper configuration ``path`` as Klipper
    would use them: includes followed, comments removed, later values over earlier
    ones, and the SAVE_CONFIG block over everything else.  Each Value's origin is
    the file it came from ("FILE, SAVE_CONFIG block" for calibrated values)."""
    path = Path(path)
    regular, saved = split_save_config(_read_text(path), str(path))
    sections: Sections = {}
    _parse_file(path, regular, sections, ())
    _parse_chunk(_strip_comments(saved.split("\n")), f"{path}, SAVE_CONFIG block", sections)
    return sections


#: At most this many lines of a configuration's leading comment are kept.
HEADER_LINES = 12


def header_comment(path: str | Path) -> tuple[str, ...]:
    """The comment lines at the top of the file ``path``, without their '#' (at most
    ``HEADER_LINES``; blank comment lines kept, leading blank lines skipped)."""
    lines: list[str] = []
    for line in _read_text(Path(path)).split("\n"):
        stripped = line.strip()
        if not stripped and not lines:
            continue
        if not stripped.startswith("#") or stripped.startswith("#*#"):
            break
        lines.append(stripped[1:].strip())
    while lines and not lines[-1]:
        lines.pop()
    return tuple(lines[:HEADER_LINES])
