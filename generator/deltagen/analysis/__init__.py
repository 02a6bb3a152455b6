"""Analysis tools on the emitted kernels: the workspace, the robot report, the
lumping error, figures and the cycle animation.

May import ``description``, ``checking`` and the derivation stages; not the CLI.
"""
