"""Vehicle parameter presets for MEDUSA-class vehicles (docs/model.md §2).

Two presets, with SNAME signs (hydrodynamic derivatives negative):

* ``farol`` (default): DSOR's simulator configuration, repository dsor-isr/farol, file
  ``farol_bringup/config/defaults/mred/sim.yaml`` (same hydrodynamics for all MEDUSA variants),
  with its thruster lag, delay and dead zone (``actuators``); ``with_ideal_thrusters()`` (a
  scenario's ``ideal: [thrusters]``) gives the same vehicle with instant thrust.
* ``ist2013``: the "Real MEDUSA Vehicle (2013)" block of hungrepo/cooperative-path-following,
  ``CPF-Medusa/Simulation/Mylibrary.mdl``, used in IST's cooperative path-following papers.

Model (seed eq. 12-13):  m_u = m - X_udot, m_v = m - Y_vdot, m_r = I_z - N_rdot,
m_uv = m_u - m_v, d_u = -X_u - X_|u|u |u|, d_v = -Y_v - Y_|v|v |v|, d_r = -N_r - N_|r|r |r|.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

# Layout of the packed per-vehicle parameter row used by the compiled kernels.
P_MU, P_MV, P_MR, P_MUV = 0, 1, 2, 3
P_XU, P_XUU, P_YV, P_YVV, P_NR, P_NRR = 4, 5, 6, 7, 8, 9
P_ARM, P_FMAX = 10, 11
P_TPOLE, P_TDELAY, P_TDZ = 12, 13, 14
N_PARAMS = 15

#: DSOR's thruster model (farol sim.yaml, ``actuators``): first-order pole [rad/s], transport
#: delay [s], and the dead zone |input| < min_input = 8.6 of max_input = 100 on the normalised
#: input, whose thrust curve F = a (gain x)^2 = f_max (x / 100)^2 makes it a dead zone of
#: f_max 0.086^2 = 0.266 N on the commanded force (docs/model.md §2).
DSOR_THRUSTER_POLE = 7.2115
DSOR_THRUSTER_DELAY = 0.345
DSOR_DEAD_ZONE_INPUT = 8.6 / 100.0


@dataclass(frozen=True)
class VehicleParams:
    """Rigid-body, added-mass, damping and thruster parameters of one vehicle (SI units)."""

    name: str
    m: float  # mass [kg]
    I_z: float  # yaw inertia [kg m^2]
    X_udot: float
    Y_vdot: float
    N_rdot: float
    X_u: float  # linear damping [kg/s]
    Y_v: float
    N_r: float  # [kg m^2/s]
    X_uu: float  # quadratic damping X_|u|u [kg/m]
    Y_vv: float
    N_rr: float  # [kg m^2]
    arm: float  # thruster lever arm l [m]
    f_max: float  # saturation of each thruster [N]
    source: str = ""
    # Thruster dynamics (docs/model.md §2): lag pole [rad/s] (0: no lag), transport delay [s],
    # dead zone on the commanded force [N].  All 0: ideal thrusters (force commanded = applied).
    thruster_pole: float = 0.0
    thruster_delay: float = 0.0
    thruster_dead_zone: float = 0.0

    @property
    def ideal_thrusters(self) -> bool:
        """True when the thrusters apply the commanded force at once (no lag, delay, dead zone)."""
        return self.thruster_pole == 0.0 and self.thruster_delay == 0.0 and \
            self.thruster_dead_zone == 0.0

    def with_ideal_thrusters(self) -> VehicleParams:
        """The same vehicle with ideal thrusters (the behaviour before thruster dynamics)."""
        return replace(self, thruster_pole=0.0, thruster_delay=0.0, thruster_dead_zone=0.0)

    @property
    def m_u(self) -> float:
        """Surge mass including added mass, m - X_udot [kg]."""
        return self.m - self.X_udot

    @property
    def m_v(self) -> float:
        """Sway mass including added mass, m - Y_vdot [kg]."""
        return self.m - self.Y_vdot

    @property
    def m_r(self) -> float:
        """Yaw inertia including added inertia, I_z - N_rdot [kg m^2]."""
        return self.I_z - self.N_rdot

    @property
    def m_uv(self) -> float:
        """Munk-moment coefficient m_u - m_v [kg]."""
        return self.m_u - self.m_v

    def d_u(self, u: float) -> float:
        """Surge damping coefficient -X_u - X_|u|u |u| [kg/s]."""
        return -self.X_u - self.X_uu * abs(u)

    def d_v(self, v: float) -> float:
        """Sway damping coefficient -Y_v - Y_|v|v |v| [kg/s]."""
        return -self.Y_v - self.Y_vv * abs(v)

    def d_r(self, r: float) -> float:
        """Yaw damping coefficient -N_r - N_|r|r |r| [kg m^2/s]."""
        return -self.N_r - self.N_rr * abs(r)

    @property
    def beta(self) -> float:
        """Quadratic surge damping beta = -X_|u|u used by the surge controller [kg/m]."""
        return -self.X_uu

    @property
    def d_lin(self) -> float:
        """Linear surge damping d_lin = -X_u [kg/s]."""
        return -self.X_u

    @property
    def max_surge_force(self) -> float:
        """Largest surge force, both thrusters at +f_max [N]."""
        return 2.0 * self.f_max

    @property
    def max_yaw_moment(self) -> float:
        """Largest yaw moment, thrusters at +-f_max: 2 l f_max [N m]."""
        return 2.0 * self.arm * self.f_max

    @property
    def top_speed(self) -> float:
        """Steady straight-line speed at full thrust: root of beta u^2 + d_lin u = 2 f_max."""
        a, b, c = self.beta, self.d_lin, -self.max_surge_force
        if a == 0.0:
            return -c / b
        return (-b + math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)

    def as_array(self) -> np.ndarray:
        """Packed row (length N_PARAMS) read by the compiled kernels; see P_* indices."""
        row = np.empty(N_PARAMS)
        row[P_MU], row[P_MV], row[P_MR], row[P_MUV] = self.m_u, self.m_v, self.m_r, self.m_uv
        row[P_XU], row[P_XUU] = self.X_u, self.X_uu
        row[P_YV], row[P_YVV] = self.Y_v, self.Y_vv
        row[P_NR], row[P_NRR] = self.N_r, self.N_rr
        row[P_ARM], row[P_FMAX] = self.arm, self.f_max
        row[P_TPOLE], row[P_TDELAY] = self.thruster_pole, self.thruster_delay
        row[P_TDZ] = self.thruster_dead_zone
        return row


FAROL = VehicleParams(
    name="farol",
    m=30.0,
    I_z=4.14,
    X_udot=-20.0,
    Y_vdot=-30.0,
    N_rdot=-0.5,
    X_u=0.0,
    Y_v=-55.1,
    N_r=-4.14,
    X_uu=-27.5,
    Y_vv=-101.0,
    N_rr=-6.23,
    arm=0.15,
    f_max=36.0,
    source="dsor-isr/farol, farol_bringup/config/defaults/mred/sim.yaml",
    # DSOR's thrusters (same sim.yaml, ``actuators``); the yaw loop is designed for them with
    # the lagged-thruster Bryson maxima (control.default_maxima, docs/model.md §3.1)
    thruster_pole=DSOR_THRUSTER_POLE,
    thruster_delay=DSOR_THRUSTER_DELAY,
    thruster_dead_zone=36.0 * DSOR_DEAD_ZONE_INPUT**2,
)

IST2013 = VehicleParams(
    name="ist2013",
    m=17.0,
    I_z=1.0,
    X_udot=-20.0,
    Y_vdot=-30.0,
    N_rdot=-8.69,
    X_u=-0.2,
    Y_v=-50.0,
    N_r=-4.14,
    X_uu=-25.0,
    Y_vv=-0.01,
    N_rr=-6.23,
    arm=0.25,
    f_max=36.0,
    source="hungrepo/cooperative-path-following, CPF-Medusa/Simulation/Mylibrary.mdl "
    "(Real MEDUSA Vehicle (2013))",
)

PRESETS: dict[str, VehicleParams] = {"farol": FAROL, "ist2013": IST2013}
DEFAULT_PRESET = "farol"

#: Typical mission speed of the seed and of the IST sea trial [m/s].
NOMINAL_SPEED = 0.5


def get_preset(name: str = DEFAULT_PRESET) -> VehicleParams:
    """Return the named preset; raises KeyError listing the known names."""
    try:
        return PRESETS[name]
    except KeyError:
        raise KeyError(f"unknown vehicle preset {name!r}; known: {sorted(PRESETS)}") from None


def pack_params(params: VehicleParams | list[VehicleParams], n: int) -> np.ndarray:
    """Stack parameter rows for ``n`` vehicles (one preset for all, or one per vehicle)."""
    if isinstance(params, VehicleParams):
        return np.tile(params.as_array(), (n, 1))
    if len(params) != n:
        raise ValueError(f"need {n} parameter sets, got {len(params)}")
    return np.stack([p.as_array() for p in params])
