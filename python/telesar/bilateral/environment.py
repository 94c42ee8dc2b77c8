"""The slave's environment in MuJoCo (issue 13): a rigid wall, a soft object, free space.

Each environment is a static geom (a plane for the wall, a box for the soft object) that only
the tool's contact geom touches, through an explicit MuJoCo contact ``<pair>`` (frictionless,
``condim`` 1; the rest of the arm passes through). The pair's parameters make the contact force
a spring-damper in the penetration ``p`` [m] with the stated stiffness ``k`` [N/m] and damping
``b`` [N s/m]. From MuJoCo's ``mj_makeImpedance`` and ``mj_referenceConstraint``
(``engine_core_constraint.c``), for the direct form ``solref = (-s, -c)`` and a flat impedance
``solimp = (d, d, ...)``: K = s / d^2, B = c / d, aref = -B v - K d r (r = -p the signed
distance, v its rate), R = (1 - d) / d * A_hat, where A_hat, MuJoCo's diagonal estimate of the
contact's inverse mass, is the sum of ``body_invweight0[:, 0]`` of the two bodies (the static
environment's is 0). The solver's force obeys R f = aref - a (a: the contact's acceleration),
that is::

    f = k p + b dp/dt - m_c d2p/dt2,  k = s / ((1 - d) A_hat),  b = c / ((1 - d) A_hat),
    m_c = d / ((1 - d) A_hat)

So ``solref = (-k (1 - d) A_hat, -b (1 - d) A_hat)`` gives k and b exactly; at rest the force is
k p to machine precision. ``d`` = ``IMPEDANCE`` = 1e-4, MuJoCo's least (mjMINIMP), makes the
contact's virtual mass m_c (1.5e-4 kg on the bundled hand) negligible.

A_hat is computed by ``mj_setConst`` at ``qpos0``; ``apply_profile`` perturbs the arm's masses
and recomputes it (realistic profile: k and b 2.8 % low). :func:`tune_contacts` restores the
stated k and b, kept in the model as ``<numeric name="telesar_env:NAME" data="k b d">``.

Stability: the contact force is applied from the state at the step's start, integrated
semi-implicitly: a mass m on a spring k and damper b at step dt is stable while
k dt^2 / 4 + b dt / 2 < m (Jury's test of the 2x2 step map). ``stiffness_limit`` accepts a
quarter of it (our choice: omega dt <= 1) with m = 1 / A_hat (1.52 kg on the bundled hand).
Details and measurements: README.md beside this file.
"""

from __future__ import annotations

import math
import numbers
import os

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from telesar.data import SCENE_XML

TOOL_GEOM = "tool_contact"  # the sphere at the tool site that touches the environment
# [m] our choice: the bundled hand box's half-thickness (models/telesar_arm.xml), so the sphere's
# front is the hand's end face, 15 mm beyond the tool site.
TOOL_RADIUS = 0.015
IMPEDANCE = 1e-4  # MuJoCo's mjMINIMP: the contact's virtual mass d / ((1 - d) A_hat) is least
SOLIMP_TAIL = (0.001, 0.5, 2.0)  # width, midpoint, power: MuJoCo's default (unused, d is flat)
STABILITY_FRACTION = 0.25  # k at most 1/4 of the stability limit (our choice: omega dt <= 1)
WALL_STIFFNESS = 50e3  # [N/m] the stiffest wall, slave_scene's default
SOFT_STIFFNESS = 500.0  # [N/m] the soft object
APPROACH_GAP = 0.02  # [m] slave_scene: the surface this far beyond the tool's contact point
WALL_SIZE = (0.3, 0.3)  # [m] half-extents of the wall's drawn face (in collision a half-space)
SOFT_SIZE = (0.05, 0.05, 0.1)  # [m] half-extents of the soft block (face 0.1 m, 0.2 m deep)
NUMERIC = "telesar_env:"  # prefix of the numerics holding each pair's (k, b, d)
KINDS = ("free", "wall", "soft")


def _vector(value, name: str) -> np.ndarray:
    """A finite (3,) float array, or ValueError naming ``name``."""
    v = np.asarray(value, dtype=float)
    if v.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def _unit(value, name: str) -> np.ndarray:
    v = _vector(value, name)
    norm = float(np.linalg.norm(v))
    if norm < 1e-9:
        raise ValueError(f"{name} must be a nonzero direction, got {v}")
    return v / norm


def stiffness_limit(mass: float, timestep: float, damping: float = 0.0) -> float:
    """[N/m] the largest contact stiffness accepted for a mass [kg] at a time step [s] with a
    damping [N s/m]: ``STABILITY_FRACTION`` of the stability limit 4 (m - b dt / 2) / dt^2."""
    return STABILITY_FRACTION * 4.0 * (mass - damping * timestep / 2.0) / timestep**2


def ensure_tool_geom(spec: mujoco.MjSpec, tool_site: str = "tool", radius: float = TOOL_RADIUS):
    """The tool's contact geom ``TOOL_GEOM``: added as a massless sphere of ``radius`` [m] at the
    site ``tool_site`` on its body if the spec has none; it collides only through pairs."""
    geom = spec.geom(TOOL_GEOM)
    if geom is not None:
        return geom
    site = spec.site(tool_site)
    if site is None:
        names = [s.name for s in spec.sites]
        raise ValueError(f"no site '{tool_site}' for the tool; the spec has {names}")
    if _number(radius, "radius [m]") <= 0:
        raise ValueError(f"radius must be > 0 [m], got {radius}")
    geom = site.parent.add_geom(
        name=TOOL_GEOM, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], pos=site.pos
    )
    geom.contype, geom.conaffinity, geom.density, geom.mass = 0, 0, 0.0, 0.0
    geom.rgba = [0.9, 0.5, 0.2, 0.5]
    return geom


def _inverse_weight(model: mujoco.MjModel, pair: int) -> float:
    """[1/kg] A_hat of a pair: body_invweight0 (translation) of both geoms' bodies."""
    bodies = model.geom_bodyid[[model.pair_geom1[pair], model.pair_geom2[pair]]]
    return float(model.body_invweight0[bodies, 0].sum())


def _number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def _gains(spec, name, stiffness, damping, tool_site, timestep) -> tuple[float, float, float]:
    """(k, b, A_hat) checked before the spec is changed: finite, k > 0, b >= 0, k within the
    stability limit; the tool's contact geom ensured (a sphere, harmless if refused here)."""
    if spec.geom(name) is not None:
        raise ValueError(f"the spec already has a geom '{name}'")
    k = _number(stiffness, f"{name}: stiffness [N/m]")
    if k <= 0:
        raise ValueError(f"{name}: stiffness must be > 0 [N/m], got {stiffness}")
    if damping is not None and _number(damping, f"{name}: damping [N s/m]") < 0:
        raise ValueError(f"{name}: damping must be >= 0 [N s/m], got {damping}")
    dt = spec.option.timestep if timestep is None else _number(timestep, "timestep [s]")
    if dt <= 0:
        raise ValueError(f"timestep must be > 0 [s], got {timestep}")
    tool = ensure_tool_geom(spec, tool_site)
    model = spec.compile()  # the environment is static: A_hat is the tool body's invweight0
    inv_weight = float(model.body_invweight0[model.geom(tool.name).bodyid[0], 0])
    mass = 1.0 / inv_weight
    # None: damping ratio 1 on MuJoCo's mass estimate, as MuJoCo's default solref (0.02, 1).
    b = 2.0 * math.sqrt(k * mass) if damping is None else float(damping)
    limit = stiffness_limit(mass, dt, b)
    if k > limit:
        raise ValueError(
            f"{name}: stiffness {k:g} N/m exceeds {limit:.4g} N/m, the limit at time step "
            f"{dt:g} s for the tool's mass estimate {mass:.3g} kg and damping {b:.3g} N s/m "
            f"(stable while k dt^2/4 + b dt/2 < m; accepted up to {STABILITY_FRACTION} of it)"
        )
    return k, b, inv_weight


def _add(spec, kind, size, point, normal, gains, rgba) -> str:
    """The static geom of the environment and its pair with the tool's contact geom."""
    name = kind[0]
    k, b, inv_weight = gains
    quat = np.zeros(4)
    mujoco.mju_quatZ2Vec(quat, normal)
    spec.worldbody.add_geom(
        name=name, type=kind[1], size=size, pos=point, quat=quat, contype=0, conaffinity=0,
        rgba=rgba,
    )  # fmt: skip
    spec.add_pair(
        name=name, geomname1=name, geomname2=TOOL_GEOM, condim=1,
        solref=_solref(k, b, IMPEDANCE, inv_weight), solimp=[IMPEDANCE, IMPEDANCE, *SOLIMP_TAIL],
    )  # fmt: skip
    spec.add_numeric(name=NUMERIC + name, data=[k, b, IMPEDANCE], size=3)
    return name


def _solref(stiffness: float, damping: float, d: float, inv_weight: float) -> list[float]:
    """MuJoCo's direct solref giving k [N/m] and b [N s/m] at impedance d (module docstring)."""
    return [-stiffness * (1.0 - d) * inv_weight, -damping * (1.0 - d) * inv_weight]


def add_wall(
    spec: mujoco.MjSpec,
    point: ArrayLike,
    normal: ArrayLike,
    stiffness: float,
    damping: float | None = None,
    *,
    name: str = "wall",
    tool_site: str = "tool",
    timestep: float | None = None,
) -> str:
    """Adds a rigid wall: the half-space behind the plane through ``point`` (3,) [m] with outward
    ``normal`` (3,) (toward the tool; world frame), of ``stiffness`` [N/m] and ``damping``
    [N s/m] (None: damping ratio 1 on MuJoCo's estimate of the tool's mass). ``timestep`` [s]
    (None: the spec's) for the stability limit. Returns the pair's name."""
    p, n = _vector(point, "point"), _unit(normal, "normal")
    gains = _gains(spec, name, stiffness, damping, tool_site, timestep)
    kind = (name, mujoco.mjtGeom.mjGEOM_PLANE)
    return _add(spec, kind, [*WALL_SIZE, 0.05], p, n, gains, [0.6, 0.6, 0.65, 0.6])


def add_soft_object(
    spec: mujoco.MjSpec,
    point: ArrayLike,
    normal: ArrayLike,
    stiffness: float = SOFT_STIFFNESS,
    damping: float | None = None,
    *,
    name: str = "soft_object",
    size: ArrayLike = SOFT_SIZE,
    tool_site: str = "tool",
    timestep: float | None = None,
) -> str:
    """Adds a soft block whose face passes through ``point`` (3,) [m] with outward ``normal``
    (3,), of half-extents ``size`` (3,) [m] (face, face, depth), ``stiffness`` [N/m] and
    ``damping`` [N s/m] (None as :func:`add_wall`). Returns the pair's name."""
    p, n = _vector(point, "point"), _unit(normal, "normal")
    half = _vector(size, "size")
    if np.any(half <= 0):
        raise ValueError(f"size must be > 0 [m], got {half}")
    gains = _gains(spec, name, stiffness, damping, tool_site, timestep)
    kind = (name, mujoco.mjtGeom.mjGEOM_BOX)
    return _add(spec, kind, half, p - half[2] * n, n, gains, [0.3, 0.7, 0.4, 0.6])


def environment_names(model: mujoco.MjModel) -> list[str]:
    """The environment pairs of a compiled model (those with a ``telesar_env:`` numeric)."""
    names = [model.numeric(i).name for i in range(model.nnumeric)]
    return [n[len(NUMERIC) :] for n in names if n.startswith(NUMERIC)]


def stated(model: mujoco.MjModel, name: str) -> tuple[float, float, float]:
    """(k [N/m], b [N s/m], d) the environment ``name`` was made with."""
    if name not in environment_names(model):
        raise ValueError(f"no environment '{name}'; the model has {environment_names(model)}")
    k, b, d = (float(v) for v in model.numeric(NUMERIC + name).data)
    return k, b, d


def contact_parameters(model: mujoco.MjModel, name: str) -> tuple[float, float, float]:
    """(k [N/m], b [N s/m], m_c [kg]) the compiled model's pair ``name`` gives now."""
    stated(model, name)  # refuses an unknown name
    pair = model.pair(name)
    d = float(pair.solimp[0])
    scale = (1.0 - d) * _inverse_weight(model, pair.id)
    return -pair.solref[0] / scale, -pair.solref[1] / scale, d / scale


def tune_contacts(model: mujoco.MjModel) -> None:
    """Sets every environment pair of ``model`` to its stated k and b (after ``apply_profile``
    changed A_hat), in place."""
    for name in environment_names(model):
        k, b, d = stated(model, name)
        pair = model.pair(name)
        model.pair_solref[pair.id] = _solref(k, b, d, _inverse_weight(model, pair.id))


def contact_force(model: mujoco.MjModel, data: mujoco.MjData, name: str) -> np.ndarray:
    """(3,) [N] the force environment ``name`` exerts on the tool now, world frame (zero when
    apart); from ``mj_contactForce`` of the contacts of its pair in ``data`` (after mj_forward)."""
    geoms = {int(model.geom(name).id), int(model.geom(TOOL_GEOM).id)}
    total, local = np.zeros(3), np.zeros(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        if {int(contact.geom1), int(contact.geom2)} != geoms:
            continue
        mujoco.mj_contactForce(model, data, i, local)
        frame = contact.frame.reshape(3, 3)  # rows: normal (geom1 -> geom2), tangents
        sign = 1.0 if contact.geom2 == model.geom(TOOL_GEOM).id else -1.0
        total += sign * frame.T @ local[:3]
    return total


def slave_scene(
    kind: str,
    stiffness: float | None = None,
    damping: float | None = None,
    gap: float = APPROACH_GAP,
    xml: str | os.PathLike | mujoco.MjSpec = SCENE_XML,
    tool_site: str = "tool",
    posture: str = "fig4",
    direction: ArrayLike | None = None,
) -> mujoco.MjSpec:
    """The slave's scene (``xml``: a path or an MjSpec, copied; by default the bundled one) with
    an environment ``kind``: "free" (nothing added), "wall" (``WALL_STIFFNESS`` by default) or
    "soft" (``SOFT_STIFFNESS``), its surface ``gap`` [m] beyond the tool's contact point at
    ``posture`` along ``direction`` (3,) (None: the hand's axis, from the tool body's origin
    through the tool site: +x at Fig. 4), facing the tool. The tool's contact geom is added in
    every kind."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if not (isinstance(gap, (int, float)) and math.isfinite(gap) and gap >= 0):
        raise ValueError(f"gap must be finite and >= 0 [m], got {gap!r}")
    spec = xml.copy() if isinstance(xml, mujoco.MjSpec) else mujoco.MjSpec.from_file(str(xml))
    tool = ensure_tool_geom(spec, tool_site)
    if kind == "free":
        if stiffness is not None or damping is not None:
            raise ValueError("free space takes no stiffness or damping")
        return spec
    model = spec.compile()
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, posture)
    if key < 0:
        raise ValueError(f"no keyframe '{posture}' in {xml}")
    mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_kinematics(model, data)
    site = model.site(tool_site).id
    if direction is None:  # the hand's axis: from its body's origin through the tool site
        direction = data.site_xpos[site] - data.xpos[model.site_bodyid[site]]
    axis = _unit(direction, "direction (None: the tool body's origin to the tool site)")
    point = data.site_xpos[site] + (tool.size[0] + gap) * axis
    if kind == "wall":
        k = WALL_STIFFNESS if stiffness is None else stiffness
        add_wall(spec, point, -axis, k, damping, tool_site=tool_site)
    else:
        k = SOFT_STIFFNESS if stiffness is None else stiffness
        add_soft_object(spec, point, -axis, k, damping, tool_site=tool_site)
    return spec
