"""Cycle time under motor limits: time-optimal motion along a fixed plate path
(``topp``, TOPP-RA on the emitted kernels) and over a free path (``ocp``, CasADi
and IPOPT), sampled (``trajectory``), solved together by ``solve`` for
``deltagen cycle``.

May import ``description``, ``checking`` and ``control``, and ``specs`` and
``lowering`` for the CasADi Functions of the free-path problem; not the CLI."""
