"""Robot descriptions: the parameters of a Delta, their rules, robot files and motor limits.

The first stage of the pipeline.  May import only the top-level utilities
(``locations``, ``status``) and the standard library, NumPy excepted: a
description is plain data.
"""
