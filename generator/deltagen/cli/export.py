"""``deltagen export-c``: the emitted C library (sources, headers and build files)
copied into a folder of the user's, or the folder it is shipped in printed."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from ..locations import generated_dir


def shipped_c_dir() -> Path:
    """Folder of the emitted C library that comes with this deltagen."""
    return generated_dir() / "c"


def c_library_files(src: Path) -> list[Path]:
    """The files of the C library in ``src`` (sources, headers, CMake, pkg-config,
    Makefile fragment), sorted; FileNotFoundError when there are none."""
    files = sorted(p for p in src.glob("*") if p.is_file())
    if not any(p.suffix == ".c" for p in files):
        raise FileNotFoundError(f"no emitted C sources in {src}")
    return files


def export_c(dest: Path, force: bool = False) -> list[Path]:
    """Copy the shipped C library into ``dest`` (created if needed).  A file of the
    same name that differs is never overwritten unless ``force``: the error names it."""
    files = c_library_files(shipped_c_dir())
    if dest.exists() and not dest.is_dir():
        raise NotADirectoryError(f"export-c DIR = {str(dest)!r}: exists and is not a folder")
    clashes = [dest / f.name for f in files
               if (dest / f.name).exists() and (dest / f.name).read_bytes() != f.read_bytes()]
    if clashes and not force:
        raise FileExistsError(f"export-c DIR = {str(dest)!r}: would overwrite "
                              f"{', '.join(p.name for p in clashes)}; give --force to replace "
                              "them, or choose an empty folder")
    dest.mkdir(parents=True, exist_ok=True)
    return [Path(shutil.copyfile(f, dest / f.name)) for f in files]


def cmd_export_c(args: argparse.Namespace) -> int:
    if args.print_dir:
        if args.dir is not None:
            raise ValueError("export-c: give either DIR or --print-dir, not both")
        print(shipped_c_dir())
        return 0
    if args.dir is None:
        raise ValueError("export-c needs DIR, the folder to copy the C library into "
                         "(or --print-dir to print where it is installed)")
    dest = Path(args.dir)
    written = export_c(dest, force=args.force)
    print(f"copied {len(written)} files of the C library into {dest}")
    print(f"  CMake: add_subdirectory({dest}) and link deltagen::kernels, "
          f"or cmake -S {dest} -B build && cmake --install build --prefix PREFIX")
    return 0


def add_command(sub) -> None:
    help_ = "copy the emitted C library (sources and build files) into a folder"
    sp_ = sub.add_parser("export-c", help=help_, description=help_)
    sp_.set_defaults(func=cmd_export_c)
    sp_.add_argument("dir", nargs="?", metavar="DIR", help="destination folder")
    sp_.add_argument("--print-dir", action="store_true",
                     help="print the folder the C library is installed in, copy nothing")
    sp_.add_argument("--force", action="store_true",
                     help="replace files of the same name that differ")
