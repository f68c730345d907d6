"""Navigation: noisy sensors and the Kalman filter whose estimate the vehicle acts on.

docs/model.md §2.1. Each vehicle measures, with white Gaussian noise at its own rate (as DSOR's
sensor simulator, dsor-isr/farol ``farol_sim/sensor_sim``, adds white noise to the true state):

* GNSS: position (North, East), std ``gnss_sigma`` per axis, at ``gnss_rate``;
* AHRS: heading, std ``heading_sigma``, and yaw rate, std ``rate_sigma``, at ``ahrs_rate``;
* DVL (bottom track): velocity over ground in body axes, std ``dvl_sigma`` per axis, at
  ``dvl_rate``.

A Kalman filter per vehicle fuses them as DSOR's navigation filter does (``nav.yaml``: a linear
Kalman filter, DVL velocities rotated with the AHRS heading, GNSS fixes), in its simplest
aided dead-reckoning form: between fixes the position is propagated with the latest DVL
velocity rotated by the estimated heading, and the heading with the latest gyro rate; each GNSS
fix and AHRS heading is a scalar Kalman update (the two horizontal axes share one variance:
the sensors' noise is isotropic), with random-walk process noise ``position_walk`` [m^2/s] and
``heading_walk`` [rad^2/s] standing for what the held samples miss. Heading innovations are
wrapped to (-pi, pi].

The controllers, guidance, triggers and modem pointing read the estimate ``XN`` = [x, y, psi, u,
v, r] (u, v the estimated velocity over ground in body axes); the physics (dynamics, channels,
optical links) stays with the true state. The normals come from a generator of their own (the
second child of the run's seed sequence), drawn in chunks outside the compiled kernel, so that a
seed gives the same noise whatever the protocol does and numba and pure Python agree bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid.numerics import jit, wrap_angle
from hybrid.vehicle.current import StepStream

NW = 6  # normals per vehicle and step: GNSS x, y; heading; yaw rate; DVL u, v
# Columns of the filter state NS (n, NNS): the latest DVL sample (u, v over ground, body axes)
# and gyro sample (r), the position variance (per axis) and the heading variance.
N_UM, N_VM, N_RM, N_PP, N_PH = range(5)
NNS = 5
# Entries of the packed parameter vector (Navigation.packed).
(Q_POS, Q_HEAD, R_GNSS, R_HEAD, E_GNSS, E_AHRS, E_DVL, S_GNSS, S_HEAD, S_RATE,
 S_DVL) = range(11)
NQ = 11


@dataclass(frozen=True)
class Navigation:
    """Sensor noise (std) and rates, and the filter's process noise (SI units, radians)."""

    gnss_sigma: float = 1.0  # m per axis (standalone GNSS: 1-3 m)
    gnss_rate: float = 5.0  # Hz
    heading_sigma: float = math.radians(0.5)  # rad (AHRS: 0.5-1 deg)
    rate_sigma: float = 0.01  # rad/s
    ahrs_rate: float = 10.0  # Hz
    dvl_sigma: float = 0.01  # m/s per axis (DSOR's simulated DVL)
    dvl_rate: float = 5.0  # Hz
    position_walk: float = 1e-3  # m^2/s, the filter's process noise
    heading_walk: float = 1e-4  # rad^2/s

    def every(self, rate: float, dt: float) -> int:
        """Steps between two samples of a sensor at ``rate`` Hz (at least 1)."""
        return max(1, round(1.0 / (rate * dt)))

    def packed(self, dt: float) -> np.ndarray:
        """The float vector the compiled filter reads (indices Q_*, R_*, E_*, S_*)."""
        q = np.zeros(NQ)
        q[Q_POS], q[Q_HEAD] = self.position_walk, self.heading_walk
        q[R_GNSS], q[R_HEAD] = self.gnss_sigma ** 2, self.heading_sigma ** 2
        q[E_GNSS] = self.every(self.gnss_rate, dt)
        q[E_AHRS] = self.every(self.ahrs_rate, dt)
        q[E_DVL] = self.every(self.dvl_rate, dt)
        q[S_GNSS], q[S_HEAD], q[S_RATE], q[S_DVL] = (self.gnss_sigma, self.heading_sigma,
                                                      self.rate_sigma, self.dvl_sigma)
        return q


def start_filter(X: np.ndarray, nav: Navigation,
                 current: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """The estimate XN and filter states NS at t = 0: the true state (the vehicle is
    initialised at launch), the held DVL and gyro samples taken from it (velocity over ground
    in body axes), and the variances of one GNSS and one AHRS sample."""
    XN = X.copy()
    NS = np.zeros((X.shape[0], NNS))
    NS[:, N_PP] = nav.gnss_sigma ** 2
    NS[:, N_PH] = nav.heading_sigma ** 2
    for i in range(X.shape[0]):
        c, s = math.cos(X[i, 2]), math.sin(X[i, 2])
        NS[i, N_UM] = X[i, 3] + c * current[0] + s * current[1]
        NS[i, N_VM] = X[i, 4] - s * current[0] + c * current[1]
        NS[i, N_RM] = X[i, 5]
        XN[i, 3], XN[i, 4] = NS[i, N_UM], NS[i, N_VM]
    return XN, NS


@jit
def navigation_step(X: np.ndarray, XN: np.ndarray, NS: np.ndarray, Q: np.ndarray,
                    W: np.ndarray, row: int, k: int, vcx: float, vcy: float, dt: float) -> None:
    """Propagate every vehicle's estimate over one step, then take the samples of the sensors
    that sample at the step's end (step index ``k`` + 1); ``W[row]`` are that step's normals.

    Propagation uses the held samples: heading += r dt, position += R(heading) (u, v) dt, the
    variances grow by the random-walk intensities; a GNSS fix or AHRS heading is a Kalman update,
    a DVL or gyro sample replaces the held one. XN's u, v, r are the held samples."""
    kk = k + 1
    gnss = kk % int(Q[E_GNSS]) == 0
    ahrs = kk % int(Q[E_AHRS]) == 0
    dvl = kk % int(Q[E_DVL]) == 0
    for i in range(X.shape[0]):
        ch = math.cos(XN[i, 2])
        sh = math.sin(XN[i, 2])
        XN[i, 0] += (ch * NS[i, N_UM] - sh * NS[i, N_VM]) * dt
        XN[i, 1] += (sh * NS[i, N_UM] + ch * NS[i, N_VM]) * dt
        XN[i, 2] += NS[i, N_RM] * dt
        pp = NS[i, N_PP] + Q[Q_POS] * dt
        ph = NS[i, N_PH] + Q[Q_HEAD] * dt
        if gnss:
            g = pp / (pp + Q[R_GNSS])
            XN[i, 0] += g * (X[i, 0] + Q[S_GNSS] * W[row, i, 0] - XN[i, 0])
            XN[i, 1] += g * (X[i, 1] + Q[S_GNSS] * W[row, i, 1] - XN[i, 1])
            pp = (1.0 - g) * pp
        if ahrs:
            g = ph / (ph + Q[R_HEAD])
            XN[i, 2] += g * wrap_angle(X[i, 2] + Q[S_HEAD] * W[row, i, 2] - XN[i, 2])
            ph = (1.0 - g) * ph
            NS[i, N_RM] = X[i, 5] + Q[S_RATE] * W[row, i, 3]
        if dvl:  # bottom track: velocity over ground in body axes
            cs = math.cos(X[i, 2])
            sn = math.sin(X[i, 2])
            NS[i, N_UM] = X[i, 3] + cs * vcx + sn * vcy + Q[S_DVL] * W[row, i, 4]
            NS[i, N_VM] = X[i, 4] - sn * vcx + cs * vcy + Q[S_DVL] * W[row, i, 5]
        NS[i, N_PP] = pp
        NS[i, N_PH] = ph
        XN[i, 3] = NS[i, N_UM]
        XN[i, 4] = NS[i, N_VM]
        XN[i, 5] = NS[i, N_RM]


def navigation_rng(seed: int) -> np.random.Generator:
    """The sensors' generator: the second child of the run's seed sequence (the current's is
    the first, hybrid.vehicle.current.current_rng)."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[1])


class NoiseStream(StepStream):
    """Standard normals (steps, n, NW), drawn in chunks (:class:`StepStream`)."""

    def __init__(self, n: int, rng: np.random.Generator) -> None:
        self.n = n
        self.rng = rng
        super().__init__(np.zeros((0, n, NW)))

    def more(self, count: int) -> np.ndarray:
        return self.rng.standard_normal((count, self.n, NW))
