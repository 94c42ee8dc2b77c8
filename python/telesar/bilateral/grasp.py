"""The operator's grasp of the master's handle (issue 13): the hand and arm as an impedance.

The operator's hand is a spring-damper between where the operator intends the handle to be
(``X_intended``, ``V_intended``) and where it is (``X_handle``, ``V_handle``), the human arm's
endpoint impedance of Hogan's "Impedance control" (1985) and of the postural measurements of
Mussa-Ivaldi, Hogan and Bizzi (1985, J. Neurosci. 5: 2732) and Tsuji, Morasso, Goto and Ito
(1995, Biol. Cybern. 72: 475). The wrench it applies, world frame, about the handle point::

    f   = K (p_intended - p_handle) + B (v_intended - v_handle)           [N]
    tau = K_rot log(R_intended R_handle^T) + B_rot (w_intended - w_handle)  [N m]

(``log``: the rotation vector, axis times angle). The force the operator applies thus depends
on how the master moves, that is on what it renders, as with a person: a master that renders
a wall stops the handle, the spring stretches, the hand pushes harder. The hand's mass is not
in this law: :attr:`HandGrasp.hand_mass` [kg] is for the master plant, which carries it as a
point mass at the handle (``telesar.models.master``'s ``hand_mass``).

Parameters (``GRIP_TABLE``: relaxed, default, stiff; ``HandGrasp()`` is the default column,
``scaled(grip)`` runs piecewise linearly through relaxed (grip 0), default (0.5), stiff (1)).
The measured values were read as public notes quote them, verbatim with their tables; the
papers themselves were not opened here:

* K [N/m]: relaxed 166.9, the endpoint stiffness along the forearm (K_yy, centre posture) at a
  5 N power grasp (Takagi, Xiong, Kambara, Koike 2020, Sci. Rep. 10: 379, Table 1; 205.2 at
  20 N: the stiffness rises linearly with the grasp); default 744, the mean fore-aft stiffness
  (K_zz) over seven postures without deliberate co-contraction (Patel, O'Neill, Artemiadis 2014,
  IEEE Trans. Biomed. Eng., Table I: 1353.4, 854.3, 701.1, 504.2, 489.2, 601.2, 704.3); stiff
  1353.4, that table's largest.
* B [N s/m]: 10.84, 20.7, 30.02, the least, the mean and the largest hand viscosity (B_yy) of
  two subjects grasping the handle at four hand locations (Tsuji, Morasso, Goto, Ito 1995,
  Table 4: 16.85, 30.02, 19.32, 10.84, 27.69, 29.09, 19.91, 11.93).
* hand_mass [kg]: 0.4465, the mean endpoint mass of 31 participants holding a handle in two
  conditions, 0.459 and 0.434 kg (Fortineau, Siegler, Makarov, Rodriguez-Ayerbe 2023, PLoS One
  18: e0295640; 0.227-0.893 kg over both experiments); a relaxed 3D hold of a HapticMaster gave
  0.554 kg (van Beek, Bergmann Tiest, Mugge, Kappers 2015, Sci. Rep. 5: 18004, one trial). Not
  scaled with the grip (co-contraction stiffens, it adds no mass). Issue 13's "about 1-2 kg" is
  not what these measurements give.
* K_rot [N m/rad]: relaxed 1.28, the mean passive wrist stiffness in flexion-extension with the
  hand closed around a handle (Formica, Charles, Zollo, Guglielmelli, Hogan, Krebs 2012,
  J. Neurophysiol. 108: 1158; radial-ulnar 1.74, pronation-supination 0.2-0.3: isotropic here,
  our simplification); default and stiff: 1.28 times K's ratio to its relaxed value (our choice:
  the wrist co-contracts with the arm; no source gives the active wrist's stiffness here).
* B_rot [N m s/rad]: K_rot B / K in each column (our choice: the translational time constant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike

import telesar._core as _core

# (relaxed, default, stiff) of each parameter; sources in the module docstring.
_K = (166.9, 744.0, 1353.4)  # [N/m] Takagi et al. 2020; Patel et al. 2014 (mean, largest)
_B = (10.84, 20.7, 30.02)  # [N s/m] Tsuji et al. 1995, Table 4 (least, mean, largest)
_K_ROT = tuple(1.28 * k / _K[0] for k in _K)  # [N m/rad] Formica et al. 2012, scaled as K
GRIP_TABLE = {
    "K": _K,
    "B": _B,
    "K_rot": _K_ROT,
    "B_rot": tuple(kr * b / k for kr, b, k in zip(_K_ROT, _B, _K, strict=True)),  # K_rot B / K
}
HAND_MASS = 0.4465  # [kg] Fortineau et al. 2023, the mean endpoint mass


def _at(key: str, grip: float) -> float:
    """A parameter at ``grip``: piecewise linear through relaxed (0), default (0.5), stiff (1)."""
    return float(np.interp(grip, (0.0, 0.5, 1.0), GRIP_TABLE[key]))


def _pose(X: ArrayLike, name: str) -> np.ndarray:
    """A (4, 4) homogeneous pose with a rotation block, or ValueError naming ``name``."""
    X = np.asarray(X, dtype=float)
    if X.shape != (4, 4):
        raise ValueError(f"{name} must have shape (4, 4), got {X.shape}")
    if not np.isfinite(X).all():
        raise ValueError(f"{name} must be finite")
    if np.abs(X[3] - _LAST_ROW).max() > 1e-9:
        raise ValueError(f"{name} must have last row (0, 0, 0, 1), got {X[3]}")
    R = X[:3, :3]
    if np.abs(R.T @ R - _EYE3).max() > 1e-6 or _det3(R) <= 0:
        raise ValueError(f"{name}[:3, :3] must be a rotation matrix")
    return X


_LAST_ROW, _EYE3 = np.array([0.0, 0.0, 0.0, 1.0]), np.eye(3)


def _det3(R: np.ndarray) -> float:
    """det of a (3, 3) by its cofactors (a tenth of np.linalg.det's time on one matrix)."""
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def _twist(V: ArrayLike, name: str) -> np.ndarray:
    V = np.asarray(V, dtype=float)
    if V.shape != (6,):
        raise ValueError(f"{name} must have shape (6,), got {V.shape}")
    if not np.isfinite(V).all():
        raise ValueError(f"{name} must be finite, got {V}")
    return V


@dataclass(frozen=True)
class HandGrasp:
    """The operator's hand and arm holding the handle: K [N/m], B [N s/m], K_rot [N m/rad],
    B_rot [N m s/rad] (isotropic), hand_mass [kg] (for the master plant; not in the law).
    Defaults: the default column of ``GRIP_TABLE`` and ``HAND_MASS`` (module docstring).
    Every field must be finite and >= 0 (hand_mass > 0): ValueError naming it."""

    K: float = GRIP_TABLE["K"][1]
    B: float = GRIP_TABLE["B"][1]
    K_rot: float = GRIP_TABLE["K_rot"][1]
    B_rot: float = GRIP_TABLE["B_rot"][1]
    hand_mass: float = HAND_MASS

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
                raise ValueError(f"{f.name} must be a number, got {type(value).__name__}")
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"{f.name} must be finite and >= 0, got {value!r}")
        if self.hand_mass <= 0:
            raise ValueError(f"hand_mass must be > 0 [kg], got {self.hand_mass!r}")

    @classmethod
    def scaled(cls, grip: float, hand_mass: float | None = None) -> HandGrasp:
        """The grasp at ``grip`` in [0, 1]: 0 relaxed, 0.5 the default, 1 stiff (the columns of
        ``GRIP_TABLE``), piecewise linear between; hand_mass as given or ``HAND_MASS`` (not
        scaled)."""
        if isinstance(grip, bool) or not isinstance(grip, (int, float, np.floating)):
            raise ValueError(f"grip must be a number in [0, 1], got {type(grip).__name__}")
        if not (math.isfinite(grip) and 0.0 <= grip <= 1.0):
            raise ValueError(f"grip must be in [0, 1] (0 relaxed, 1 stiff), got {grip!r}")
        mass = cls.hand_mass if hand_mass is None else hand_mass
        return cls(*(_at(key, grip) for key in GRIP_TABLE), hand_mass=mass)

    def wrench(
        self, X_intended: ArrayLike, V_intended: ArrayLike, X_handle: ArrayLike, V_handle: ArrayLike
    ) -> np.ndarray:
        """(6,) [N; N m] the wrench the hand applies to the handle, world frame, the torque
        about the handle point, from the intended pose X_intended (4, 4) and twist V_intended
        (6,) [m/s; rad/s] and the handle's X_handle (4, 4), V_handle (6,) (world frame,
        [linear; angular], the linear velocity of the handle point)."""
        Xi, Xh = _pose(X_intended, "X_intended"), _pose(X_handle, "X_handle")
        Vi, Vh = _twist(V_intended, "V_intended"), _twist(V_handle, "V_handle")
        # The simulated operator's law (cpp/sim/simulated_operator.hpp), the one implementation.
        return _core.grasp_wrench(self.K, self.B, self.K_rot, self.B_rot, Xi, Vi, Xh, Vh)

    def natural_frequency(self, mass: float) -> float:
        """[rad/s] sqrt(K / m) of the grasp driving a mass [kg] (the hand's plus the handle's)."""
        return math.sqrt(self.K / _positive(mass, "mass"))

    def damping_ratio(self, mass: float) -> float:
        """B / (2 sqrt(K m)) of the grasp driving a mass [kg] (inf when K = 0)."""
        m = _positive(mass, "mass")
        return math.inf if self.K == 0 else self.B / (2.0 * math.sqrt(self.K * m))


def _positive(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        raise ValueError(f"{name} must be a number [kg], got {type(value).__name__}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0 [kg], got {value!r}")
    return float(value)
