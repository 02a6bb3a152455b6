"""``deltagen lumping``: the lumped-against-rod torque table of docs/lumping.md
(``analysis.lumping``), and its figure."""

from __future__ import annotations

from ..analysis.lumping import (cycle_excess, lumping_figure, markdown_table, preset_rows,
                                update_documented_table, DOC_PAGE)
from .checks import DEFAULT_OUT, out_file


def _arguments(ap) -> None:
    ap.add_argument("--update-docs", action="store_true",
                    help="rewrite the table in docs/lumping.md")
    ap.add_argument("--figure", nargs="?", const=DEFAULT_FIGURE,
                    help="also draw the torque differences: into this PNG file or existing "
                    f"directory; alone, ./{DEFAULT_OUT}/{FIGURE_NAME}")


def add_command(sub) -> None:
    """``deltagen lumping``: the lumped-against-rod table (and figure) of docs/lumping.md."""
    help_ = "torque error of Codourey's lumping against the rod model, on the presets"
    sp_ = sub.add_parser("lumping", help=help_, description=help_)
    _arguments(sp_)
    sp_.set_defaults(func=_run)


def main(argv: list[str] | None = None) -> int:
    """Print the table; --update-docs writes it into docs/lumping.md, --figure draws a PNG."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m deltagen.cli.lumping",
                                 description=__doc__.splitlines()[0])
    _arguments(ap)
    return _run(ap.parse_args(argv))


FIGURE_NAME = "lumping_error.png"
#: --figure without a value: the default place of every command's output.
DEFAULT_FIGURE = object()


def _run(args) -> int:
    import sys

    path = None
    if args.figure is not None:
        from ..extras import import_optional
        import_optional("matplotlib", "deltagen lumping --figure")
        path = out_file("--figure", None if args.figure is DEFAULT_FIGURE else args.figure,
                        FIGURE_NAME, (".png",))
    table = markdown_table(preset_rows())
    print(table)
    for line in cycle_excess():
        print(line, file=sys.stderr)
    if path is not None:
        print(f"wrote {lumping_figure(path)}")
    if args.update_docs:
        from ..locations import repository_dir
        if repository_dir() is None:
            raise ValueError("--update-docs rewrites docs/lumping.md of a source checkout; "
                             "this deltagen is an installed package")
        page = repository_dir() / DOC_PAGE
        print(f"{page}: {'updated' if update_documented_table(page, table) else 'already current'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
