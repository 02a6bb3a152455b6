"""Cycle time under motor limits: time-optimal motion along a fixed plate path
(``topp``, TOPP-RA on the emitted kernels) and over a free path (``ocp``, CasADi
and IPOPT), sampled (``trajectory``), solved together by ``solve`` for
``deltagen cycle``."""
