"""Building and checking emitted code: strict C99 compiles, the comparison of C
with NumPy, and the loading of the emitted NumPy modules.

Works on emitted files; may import ``description`` (and the stages above it
only where a check needs the derivation).
"""
