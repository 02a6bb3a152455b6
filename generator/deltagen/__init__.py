"""deltagen: a symbolic-to-code model generator for Delta parallel robots.

The subpackages are the stages of the pipeline, data flowing one way:

    description  robot parameters, their rules, robot files, motor limits
    derivation   SymPy: geometry, closure, kinematics, dynamics, energies
    specs        the frozen KernelSpec of every kernel of a model
    lowering     CasADi SX, derivative kernels, the registry of models
    emission     C99 and NumPy through the templates; the generation pipeline
    checking     compiling and checking emitted code, loading NumPy modules
    analysis     workspace, report, lumping error, figures
    peers        MJCF and the MuJoCo simulation of the same robot
    control      controllers and plants on the emitted kernels
    cycle        cycle time under motor limits
    cli          the ``deltagen`` command

Each stage imports only the stages above it; ``api`` (the Python ``Delta``
layer), ``locations``, ``status`` and ``extras`` sit at the top level.
"""
