"""Communication channels: acoustic (omnidirectional, slow) and optical (directional, fast).

docs/model.md §7.  Pure functions and small frozen configs plus explicit state arrays, so that the
simulator loop can call them per step without hidden state.  Randomness only through the numpy
``Generator`` passed in, with a fixed number of draws per call, so a seed fixes every outcome.

Acoustic: delay d / c (c = 1500 m/s), packet duration bits / bitrate, range limit, loss
probability (constant, optionally combined with a Thorp-absorption SNR model), half-duplex
(a modem cannot transmit twice at once and loses what arrives while it transmits) and optional
collisions (two receptions overlapping at one modem are both lost).  The propagation delay uses
the distance at send time (vehicles move ~0.5 mm during a 1 ms propagation per metre).

Optical: a link (i, j) is up when d_ij <= R_opt and each modem points within half the aperture
of the other: |wrap(beta_ij - psi_i - theta_i)| <= aperture / 2 and the same from j.  Modems
rotate at a finite rate; pointing uses the neighbour's estimated position on its known path;
the search sweeps 180 deg centred on the pointing angle, in both directions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hybrid.numerics import jit, wrap_angle
from hybrid.vehicle.paths import from_abreast, path_pose

SOUND_SPEED = 1500.0  # m/s
#: Beer-Lambert attenuation coefficients c [1/m] (docs/model.md §7.2).
WATER_ATTENUATION = {"pure_sea": 0.056, "clear_ocean": 0.151, "coastal": 0.398, "harbour": 2.19}


# ----------------------------------------------------------------------------- acoustic


def thorp_db_per_km(f_khz: float) -> float:
    """Thorp absorption 10 log a(f) [dB/km], f in kHz."""
    f2 = f_khz * f_khz
    return 0.11 * f2 / (1.0 + f2) + 44.0 * f2 / (4100.0 + f2) + 2.75e-4 * f2 + 0.003


def transmission_loss_db(d: float, f_khz: float) -> float:
    """Practical spreading (15 log10 d) plus Thorp absorption over d metres [dB]."""
    return 15.0 * math.log10(max(d, 1.0)) + thorp_db_per_km(f_khz) * d / 1000.0


@dataclass(frozen=True)
class AcousticConfig:
    """Acoustic modem and medium; ``snr50_db`` None disables the SNR loss model."""

    sound_speed: float = SOUND_SPEED
    bitrate: float = 640.0  # bit/s
    range_max: float = 2000.0  # m
    p_loss: float = 0.0
    half_duplex: bool = True
    collisions: bool = True
    freq_khz: float = 25.0
    source_level_db: float = 170.0
    noise_level_db: float = 70.0
    snr50_db: float | None = None  # SNR at which half the packets are lost
    snr_width_db: float = 2.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.p_loss <= 1.0:
            raise ValueError("p_loss must be a probability")
        if self.sound_speed <= 0.0 or self.bitrate <= 0.0 or self.range_max <= 0.0:
            raise ValueError("sound speed, bitrate and range must be positive")

    def packet_duration(self, bits: int) -> float:
        """Time to emit ``bits`` [s] (64-byte frame at 640 bit/s: 0.8 s)."""
        return bits / self.bitrate

    def propagation_delay(self, d: float) -> float:
        return d / self.sound_speed

    def loss_probability(self, d: float) -> float:
        """Probability that a packet over distance d is lost (1 beyond range)."""
        if d > self.range_max:
            return 1.0
        p = self.p_loss
        if self.snr50_db is not None:
            tl = transmission_loss_db(d, self.freq_khz)
            snr = self.source_level_db - tl - self.noise_level_db
            p_snr = 1.0 / (1.0 + math.exp((snr - self.snr50_db) / self.snr_width_db))
            p = 1.0 - (1.0 - p) * (1.0 - p_snr)
        return p


@dataclass
class AcousticState:
    """Per-modem rings of recent transmit and receive intervals (explicit, resettable)."""

    n: int
    ring: int = 8
    tx: np.ndarray = field(init=False)  # (n, ring, 2) start, end
    rx: np.ndarray = field(init=False)  # (n, ring, 3) start, end, transmission id
    tx_ptr: np.ndarray = field(init=False)
    rx_ptr: np.ndarray = field(init=False)
    next_id: int = 0

    def __post_init__(self) -> None:
        self.tx = np.full((self.n, self.ring, 2), -np.inf)
        self.rx = np.full((self.n, self.ring, 3), -np.inf)
        self.tx_ptr = np.zeros(self.n, dtype=np.int64)
        self.rx_ptr = np.zeros(self.n, dtype=np.int64)

    def busy_until(self, i: int) -> float:
        """End of modem i's latest transmission."""
        return float(self.tx[i, :, 1].max())


@dataclass(frozen=True, eq=False)
class Transmission:
    """One acoustic packet: per receiver arrival interval and whether the medium delivered it."""

    tx_id: int
    src: int
    t_start: float
    t_end: float
    arrive_start: np.ndarray  # (n,) inf where not addressed
    arrive_end: np.ndarray
    medium_ok: np.ndarray  # (n,) bool: in range and not lost (collisions checked on delivery)


def transmit(cfg: AcousticConfig, st: AcousticState, rng: np.random.Generator, t: float,
             src: int, positions: np.ndarray, bits: int,
             dst_mask: np.ndarray | None = None) -> Transmission | None:
    """Start a packet from ``src`` at time t; None if src is still transmitting (half-duplex).

    Exactly n uniform draws are taken per accepted call, whatever the mask, for determinism.
    """
    n = st.n
    if cfg.half_duplex and t < st.busy_until(src):
        return None
    draws = rng.random(n)
    dur = cfg.packet_duration(bits)
    mask = np.ones(n, dtype=bool) if dst_mask is None else np.asarray(dst_mask, dtype=bool).copy()
    mask[src] = False
    d = np.hypot(positions[:, 0] - positions[src, 0], positions[:, 1] - positions[src, 1])
    a_start = np.where(mask, t + d / cfg.sound_speed, np.inf)
    a_end = a_start + dur
    ok = np.zeros(n, dtype=bool)
    tx_id = st.next_id
    st.next_id += 1
    for j in np.flatnonzero(mask):
        ok[j] = draws[j] >= cfg.loss_probability(float(d[j]))
        if ok[j]:
            p = st.rx_ptr[j] % st.ring
            st.rx[j, p] = (a_start[j], a_end[j], tx_id)
            st.rx_ptr[j] += 1
    p = st.tx_ptr[src] % st.ring
    st.tx[src, p] = (t, t + dur)
    st.tx_ptr[src] += 1
    return Transmission(tx_id, src, t, t + dur, a_start, a_end, ok)


def delivered(cfg: AcousticConfig, st: AcousticState, tx: Transmission, dst: int) -> bool:
    """Decide at arrival end whether ``dst`` decoded ``tx`` (medium, half-duplex, collisions)."""
    if not tx.medium_ok[dst]:
        return False
    a0, a1 = tx.arrive_start[dst], tx.arrive_end[dst]
    if cfg.half_duplex:
        tx_iv = st.tx[dst]
        if np.any((tx_iv[:, 0] < a1) & (tx_iv[:, 1] > a0)):
            return False
    if cfg.collisions:
        rx_iv = st.rx[dst]
        other = rx_iv[:, 2] != tx.tx_id
        if np.any(other & (rx_iv[:, 0] < a1) & (rx_iv[:, 1] > a0)):
            return False
    return True


# ----------------------------------------------------------------------------- optical


def beer_lambert_range(c: float, c_ref: float = WATER_ATTENUATION["clear_ocean"],
                       range_ref: float = 100.0) -> float:
    """Optical range for attenuation c, calibrated so that c_ref gives range_ref [m].

    P = P0 exp(-c d) reaches the receiver threshold at the same optical depth c d.
    """
    if c <= 0.0:
        raise ValueError("attenuation coefficient must be positive")
    return range_ref * c_ref / c


@dataclass(frozen=True)
class OpticalConfig:
    """Optical modem: range [m], full aperture [rad], rotation and sweep rates [rad/s]."""

    range_max: float = 100.0
    aperture: float = math.radians(20.0)
    rotation_rate: float = math.radians(90.0)
    search_arc: float = math.pi
    bitrate: float = 2.5e6

    @property
    def half_aperture(self) -> float:
        return 0.5 * self.aperture

    def beam_offsets(self) -> np.ndarray:
        """Beam positions covering the search arc, centre first then alternating sides.

        A 180 deg arc with a 20 deg beam holds nine positions: 0, +20, -20, ..., +80, -80 deg.
        """
        m = int(math.floor(self.search_arc / self.aperture + 1e-9))
        m = m if m % 2 == 1 else m - 1
        out = [0.0]
        for q in range(1, (m - 1) // 2 + 1):
            out += [q * self.aperture, -q * self.aperture]
        return np.array(out)


@jit
def bearing(xi: float, yi: float, xj: float, yj: float) -> float:
    """Inertial bearing from i to j [rad] (x North, y East)."""
    return math.atan2(yj - yi, xj - xi)


@jit
def pointing_angle(xi: float, yi: float, psi_i: float, xj_hat: float, yj_hat: float) -> float:
    """Body-frame modem angle theta_i = atan2(yj_hat - yi, xj_hat - xi) - psi_i, wrapped."""
    return wrap_angle(math.atan2(yj_hat - yi, xj_hat - xi) - psi_i)


@jit
def aligned(xi: float, yi: float, psi_i: float, theta_i: float, xj: float, yj: float,
            half_aperture: float) -> bool:
    """Whether modem i's beam (body angle theta_i) contains vehicle j."""
    return abs(wrap_angle(bearing(xi, yi, xj, yj) - psi_i - theta_i)) <= half_aperture


@jit
def link_up(xi: float, yi: float, psi_i: float, theta_i: float, xj: float, yj: float,
            psi_j: float, theta_j: float, range_max: float, half_aperture: float) -> bool:
    """Optical link test: in range and each modem points at the other within the aperture."""
    dx = xj - xi
    dy = yj - yi
    if dx * dx + dy * dy > range_max * range_max:
        return False
    return aligned(xi, yi, psi_i, theta_i, xj, yj, half_aperture) and aligned(
        xj, yj, psi_j, theta_j, xi, yi, half_aperture
    )


@jit
def rotate_towards(theta: float, target: float, rate: float, dt: float) -> float:
    """Turn a modem from theta toward target the short way, at most rate dt; wrapped."""
    err = wrap_angle(target - theta)
    step = rate * dt
    if abs(err) <= step:
        return wrap_angle(target)
    return wrap_angle(theta + (step if err > 0.0 else -step))


@jit
def sweep_step(offset: float, direction: float, rate: float, dt: float,
               half_arc: float) -> tuple:
    """Triangle sweep of the search offset over [-half_arc, half_arc], bouncing at the ends.

    Starting at offset 0 it goes to one side, then across to the other (both directions).
    Returns (offset, direction).
    """
    o = offset + direction * rate * dt
    if o > half_arc:
        return 2.0 * half_arc - o, -1.0
    if o < -half_arc:
        return -2.0 * half_arc - o, 1.0
    return o, direction


def nested_scan_offset(t: float, dwell: float, offsets: np.ndarray, role: int) -> float:
    """Two-modem scan over beam positions: role 0 steps every dwell, role 1 every m dwells.

    Both modems visit all m x m pairs of beam positions within m^2 dwells.
    """
    m = len(offsets)
    slot = int(math.floor(t / dwell))
    idx = slot % m if role == 0 else (slot // m) % m
    return float(offsets[idx])


@jit
def estimated_position(seg: np.ndarray, meta: np.ndarray, S_hat: float, K_sn: float) -> tuple:
    """Neighbour position p_j(S_hat_j) on its known lane, from its normalised estimate."""
    s = from_abreast(seg, meta, S_hat * K_sn)
    x, y, _, _ = path_pose(seg, meta, s)
    return x, y


@dataclass
class OpticalModems:
    """Explicit per-vehicle modem state: body angle, search offset and sweep direction."""

    n: int
    theta: np.ndarray = field(init=False)
    offset: np.ndarray = field(init=False)
    direction: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.theta = np.zeros(self.n)
        self.offset = np.zeros(self.n)
        self.direction = np.ones(self.n)

    def start_search(self, i: int, direction: float = 1.0) -> None:
        self.offset[i] = 0.0
        self.direction[i] = 1.0 if direction >= 0.0 else -1.0

    def step(self, cfg: OpticalConfig, i: int, theta_point: float, dt: float,
             searching: bool, sweep_rate: float | None = None) -> float:
        """Advance modem i one step toward theta_point (+ search offset); returns theta."""
        if searching:
            rate = cfg.rotation_rate if sweep_rate is None else sweep_rate
            self.offset[i], self.direction[i] = sweep_step(
                self.offset[i], self.direction[i], rate, dt, 0.5 * cfg.search_arc
            )
            target = theta_point + self.offset[i]
        else:
            target = theta_point
        self.theta[i] = rotate_towards(self.theta[i], target, cfg.rotation_rate, dt)
        return float(self.theta[i])
