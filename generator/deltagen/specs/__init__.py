"""Kernel specifications: the typed, frozen form of every kernel (name, ports,
shapes, doc, program, checks) between derivation and lowering.

May import ``description`` and ``derivation``.
"""
