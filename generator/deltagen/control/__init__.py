"""Control of Delta robots with the emitted kernels (docs/control.md).

Runs on the emitted NumPy modules: may import ``description`` and ``checking``
(and ``locations``); never the derivation, the emitters or the CLI.

Modules, one concern each:

* ``trajectories``: pick-and-place benchmark cycle, straight lines, conveyor
  target, Cartesian-to-joint references.
* ``workspace``: where in a preset's workspace to place the benchmarks.
* ``plant``: closed-loop plant simulation (forward dynamics of a model module,
  motor current lag, saturation, encoder quantisation, seeded noise; optional
  joint friction, two-mass gearbox compliance, computation delay).
* ``friction``: the friction model, and its least-squares fit from a run.
* ``loop``: margins and bandwidth of the sampled joint PD loop; ``loop_sim``:
  the same loop simulated, to check them.
* ``controllers``: Codourey's (1996, section 5, Fig. 5-6) PD and feedforward
  controllers with mass-matrix decoupling.
* ``task_space``: the thesis's (Rodriguez 2012, chapter 3) task-function P and
  PI controllers of a velocity-controlled Delta, and their robustness analysis.
* ``experiments``: the runs that reproduce the papers' tables.
* ``jerk_profile``: jerk-limited point-to-point motion, the Python reference
  of the C generator.
* ``c_example``, ``c_loop``, ``c_closed_loop``: the C controllers of
  examples/controller (the replay cycle; the real-loop controller's binding
  and its closed loop with the plant).
* ``figures``: the PNG figures of docs/figures.
"""
