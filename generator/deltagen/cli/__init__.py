"""The command line (``deltagen --help``): one module per group of commands.

The top of the pipeline: may import every other subpackage; nothing imports it.
"""

from .app import main

__all__ = ["main"]
