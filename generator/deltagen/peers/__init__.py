"""Independent peers built from the same robot description: the MJCF text of a
Delta and its MuJoCo simulation.

May import ``description``, ``checking`` and ``analysis``; not the CLI.
"""
