"""A minimal MJCF of the lumped Delta for the benchmark (no generator/deltagen/mujoco_model.py
existed when this was written; switch to it once it does).

The same mechanical model as the emitted kernels (Codourey's lumped masses):
three arms on hinges (mass m_b at r_Gb, inertia I_b about the motor axis with
i_motor as armature), a plate point of mass m_nt on three slide joints (it only
translates), and each loop closed by an equality constraint holding a spatial
tendon from the elbow to the plate joint pair at length l_b (the forearm: no
mass of its own, its mass is lumped at both ends).  qpos = (q1, q2, q3, x, y, z).
"""

from __future__ import annotations

import math

PHI = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)
TINY = 1e-9  # inertia of directions no joint can move (kg m^2)


def lumped(p) -> dict[str, float]:
    """Codourey's lumped quantities (conventions file, "Parameters")."""
    r_a, r_b, l_a, l_b, m_plate, m_payload, m_fa, m_arm, m_el, i_motor, r, g = p
    m_b = m_arm + m_el + r * m_fa
    r_gb = l_a * (m_arm / 2 + m_el + r * m_fa) / m_b
    i_b = i_motor + l_a ** 2 * (m_arm / 3 + m_el + r * m_fa)
    return {"m_nt": m_plate + m_payload + 3 * (1 - r) * m_fa, "m_b": m_b, "r_gb": r_gb,
            "i_b": i_b, "i_com": max(i_b - i_motor - m_b * r_gb ** 2, TINY)}


def _arm(i: int, p, lm) -> str:
    r_a, l_a = p[0], p[2]
    phi = PHI[i]
    quat = f"{math.cos(phi / 2):.17g} 0 0 {math.sin(phi / 2):.17g}"
    pos = f"{r_a * math.cos(phi):.17g} {r_a * math.sin(phi):.17g} 0"
    return f"""
    <body name="arm{i + 1}" pos="{pos}" quat="{quat}">
      <joint name="q{i + 1}" type="hinge" axis="0 1 0" armature="{p[9]:.17g}"/>
      <inertial pos="{lm['r_gb']:.17g} 0 0" mass="{lm['m_b']:.17g}"
                diaginertia="{TINY} {lm['i_com']:.17g} {lm['i_com']:.17g}"/>
      <site name="elbow{i + 1}" pos="{l_a:.17g} 0 0"/>
    </body>"""


def mjcf(p, timestep: float = 1e-4, integrator: str = "Euler", stiff: bool = True) -> str:
    """The MJCF text of robot p (parameters in the conventions' order).

    stiff: equality constraints with solref time constant 2 timesteps,
    impedance 0.9999 and solver tolerance 1e-12, the accuracy a careful user
    would ask MuJoCo for; otherwise MuJoCo's defaults.
    """
    lm = lumped(p)
    r_a, r_b, l_a, l_b = p[:4]
    sites = "".join(f'\n      <site name="pair{i + 1}" pos="{r_b * math.cos(f):.17g} '
                    f'{r_b * math.sin(f):.17g} 0"/>' for i, f in enumerate(PHI))
    tendons = "".join(f'\n    <spatial name="forearm{i + 1}"><site site="elbow{i + 1}"/>'
                      f'<site site="pair{i + 1}"/></spatial>' for i in range(3))
    # At qpos = 0 (arms horizontal, plate at the origin) each tendon is r_a - r_b + l_a
    # long; the equality holds length - length(qpos0) = polycoef[0].
    offset = l_b - (r_a - r_b + l_a)
    soft = (f' solref="{2 * timestep:.17g} 1" solimp="0.9999 0.9999 0.001 0.5 2"'
            if stiff else "")
    eqs = "".join(f'\n    <tendon tendon1="forearm{i + 1}" polycoef="{offset:.17g} 0 0 0 0"'
                  f'{soft}/>' for i in range(3))
    arms = "".join(_arm(i, p, lm) for i in range(3))
    solver = ' tolerance="1e-12"' if stiff else ""
    return f"""<mujoco model="delta_lumped">
  <option timestep="{timestep:.17g}" gravity="0 0 {-p[11]:.17g}" integrator="{integrator}"{solver}>
    <flag contact="disable"/>
  </option>
  <worldbody>{arms}
    <body name="plate">
      <joint name="px" type="slide" axis="1 0 0"/>
      <joint name="py" type="slide" axis="0 1 0"/>
      <joint name="pz" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{lm['m_nt']:.17g}" diaginertia="{TINY} {TINY} {TINY}"/>{sites}
    </body>
  </worldbody>
  <tendon>{tendons}
  </tendon>
  <equality>{eqs}
  </equality>
</mujoco>
"""
