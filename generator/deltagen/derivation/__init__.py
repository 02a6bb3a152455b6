"""Derivation with SymPy: symbols, geometry, the closure constraints, kinematics,
dynamics (virtual work and energies through Lagrange), forces and identification.

Each kernel is derived as a straight-line ``program.Program``.  May import
``description`` and ``status``; never a printer, CasADi or anything downstream.
"""
