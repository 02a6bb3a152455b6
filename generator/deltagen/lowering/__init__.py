"""Lowering: kernel specs to CasADi SX Functions, their derivative kernels by
algorithmic differentiation, operation counts, and the registry of models.

May import ``description``, ``derivation`` and ``specs``.
"""
