"""Emission: C99 and NumPy from the lowered kernels through the Jinja templates,
and the generation pipeline that writes ``generated/`` atomically.

May import every stage above it (``description`` to ``lowering``).
"""
