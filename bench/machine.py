"""The description of the machine and the software a benchmark ran on."""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

from .build import REPO_DIR, compiler_version, run

PACKAGES = ("numpy", "sympy", "casadi", "mujoco", "pin")


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def git_commit() -> str:
    try:
        head = run(["git", "-C", str(REPO_DIR), "rev-parse", "--short", "HEAD"]).stdout.strip()
        dirty = run(["git", "-C", str(REPO_DIR), "status", "--porcelain", "--",
                     "generated", "generator", "templates"]).stdout.strip()
    except (OSError, subprocess.CalledProcessError):  # no git: not an error for a benchmark
        return "unknown"
    return head + (" (generator or generated/ modified)" if dirty else "")


def generated_state() -> str:
    """Whether generated/ comes from the current generator source (its manifest's hash)."""
    import json

    from deltagen.emission.pipeline import input_hash

    try:
        manifest = json.loads((REPO_DIR / "generated" / "manifest.json").read_text("utf-8"))
    except (OSError, ValueError):
        return "no manifest"
    if manifest.get("input_sha256") == input_hash():
        return "up to date with the generator source"
    return ("stale: made by another generator source than the current one (the operation "
            "counts, from the current source, may not match the timed code)")


def description() -> list[tuple[str, str]]:
    """(label, value) rows for the report."""
    versions = []
    for name in PACKAGES:
        try:
            versions.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{name} (absent)")
    return [
        ("date (UTC)", datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M")),
        ("CPU", f"{cpu_model()}, {os.cpu_count()} logical CPUs (shared machine)"),
        ("OS", f"{platform.system()} {platform.release()}"),
        ("C compiler", compiler_version()),
        ("Python", f"{platform.python_version()}; " + ", ".join(versions)),
        ("commit", git_commit()),
        ("generated/", generated_state()),
    ]
