"""Communication channels: acoustic (omnidirectional, slow) and optical (directional, fast).

docs/model.md §7.  Pure functions and small frozen configs plus explicit state arrays, so that the
simulator loop can call them per step without hidden state.  Randomness only through the numpy
``Generator`` passed in, with a fixed number of draws per call, so a seed fixes every outcome.

Acoustic: one shared medium.  Every packet reaches every modem within range after d / c
(c = 1500 m/s) and lasts bits / bitrate there, addressed to that modem or not; loss from an SNR
model (practical spreading plus Thorp absorption, with a floor probability) or a constant
probability; half-duplex (a modem cannot transmit twice at once and loses what arrives while it
transmits) and optional collisions (two packets overlapping at one modem are both lost, whoever
they are addressed to).  Channel access is CSMA with a randomized binary exponential back-off.
The propagation delay uses the distance at send time (vehicles move ~0.5 mm during a 1 ms
propagation per metre).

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
LOSS_MODELS = ("snr", "fixed")
#: Listen-before-talk guard [s] around a reception (docs/model.md §7.1).
GUARD = 0.05


# ----------------------------------------------------------------------------- acoustic


def thorp_db_per_km(f_khz: float) -> float:
    """Thorp absorption 10 log a(f) [dB/km], f in kHz."""
    f2 = f_khz * f_khz
    return 0.11 * f2 / (1.0 + f2) + 44.0 * f2 / (4100.0 + f2) + 2.75e-4 * f2 + 0.003


def transmission_loss_db(d, f_khz: float):
    """Practical spreading (15 log10 d) plus Thorp absorption over d metres [dB] (d: float or
    array)."""
    return 15.0 * np.log10(np.maximum(d, 1.0)) + thorp_db_per_km(f_khz) * np.asarray(d) / 1000.0


@dataclass(frozen=True)
class AcousticConfig:
    """Acoustic modem and medium (docs/model.md §7.1).

    ``loss_model`` ``snr``: a packet over d metres is lost with probability
    p_loss + (1 - p_loss) p_snr(d), p_loss the floor and p_snr logistic in
    SNR = SL - TL(d) - (NL + 10 log10 B) around ``snr50_db``; ``fixed``: p_loss at any distance
    within range.
    """

    sound_speed: float = SOUND_SPEED
    bitrate: float = 640.0  # bit/s
    range_max: float = 2000.0  # m
    p_loss: float = 0.0
    half_duplex: bool = True
    collisions: bool = True
    loss_model: str = "snr"
    freq_khz: float = 25.0
    source_level_db: float = 170.0  # dB re 1 uPa at 1 m
    noise_level_db: float = 70.0  # noise spectral density, dB re 1 uPa^2/Hz
    bandwidth_khz: float = 5.0
    snr50_db: float = 0.0  # SNR at which half the packets are lost
    snr_width_db: float = 2.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.p_loss <= 1.0:
            raise ValueError("p_loss must be a probability")
        if self.sound_speed <= 0.0 or self.bitrate <= 0.0 or self.range_max <= 0.0:
            raise ValueError("sound speed, bitrate and range must be positive")
        if self.loss_model not in LOSS_MODELS:
            raise ValueError(f"loss_model must be one of {LOSS_MODELS}")
        if self.freq_khz <= 0.0 or self.bandwidth_khz <= 0.0 or self.snr_width_db <= 0.0:
            raise ValueError("frequency, bandwidth and SNR width must be positive")

    def packet_duration(self, bits: int) -> float:
        """Time to emit ``bits`` [s] (64-byte frame at 640 bit/s: 0.8 s)."""
        return bits / self.bitrate

    def propagation_delay(self, d: float) -> float:
        return d / self.sound_speed

    def snr_db(self, d):
        """SNR [dB] at d metres: SL - TL(d) - NL - 10 log10 B (d: float or array)."""
        return (self.source_level_db - transmission_loss_db(d, self.freq_khz)
                - self.noise_level_db - 10.0 * math.log10(self.bandwidth_khz * 1000.0))

    def loss_probabilities(self, d: np.ndarray) -> np.ndarray:
        """Probability that a packet over each distance is lost (1 beyond range)."""
        d = np.asarray(d, dtype=float)
        p = np.full(d.shape, self.p_loss)
        if self.loss_model == "snr":
            z = np.clip((self.snr_db(d) - self.snr50_db) / self.snr_width_db, -700.0, 700.0)
            p = 1.0 - (1.0 - p) * (1.0 - 1.0 / (1.0 + np.exp(z)))
        return np.where(d > self.range_max, 1.0, p)

    def loss_probability(self, d: float) -> float:
        """Probability that a packet over distance d is lost (1 beyond range)."""
        return float(self.loss_probabilities(np.array([d]))[0])


@dataclass
class AcousticState:
    """Per-modem rings of recent transmit and receive intervals (explicit, resettable).

    Every packet is recorded at every modem within range (a receive interval), whether it is
    addressed to that modem or not; ``cw`` is each modem's back-off window [s].
    """

    n: int
    ring: int = 16
    tx: np.ndarray = field(init=False)  # (n, ring, 2) start, end
    rx: np.ndarray = field(init=False)  # (n, ring, 3) start, end, transmission id
    tx_ptr: np.ndarray = field(init=False)
    rx_ptr: np.ndarray = field(init=False)
    cw: np.ndarray = field(init=False)  # (n,) back-off window; 0 until the first access
    next_id: int = 0

    def __post_init__(self) -> None:
        self.tx = np.full((self.n, self.ring, 2), -np.inf)
        self.rx = np.full((self.n, self.ring, 3), -np.inf)
        self.tx_ptr = np.zeros(self.n, dtype=np.int64)
        self.rx_ptr = np.zeros(self.n, dtype=np.int64)
        self.cw = np.zeros(self.n)

    def busy_until(self, i: int) -> float:
        """End of modem i's latest transmission."""
        return float(self.tx[i, :, 1].max())


@dataclass(frozen=True, eq=False)
class Transmission:
    """One acoustic packet: per modem arrival interval and whether that modem can decode it."""

    tx_id: int
    src: int
    t_start: float
    t_end: float
    arrive_start: np.ndarray  # (n,) when the packet would begin at each modem (inf at src)
    arrive_end: np.ndarray
    medium_ok: np.ndarray  # (n,) bool: in range and not lost (collisions checked on delivery)
    heard: np.ndarray  # (n,) bool: within range (recorded at that modem's receiver)


def transmit(cfg: AcousticConfig, st: AcousticState, rng: np.random.Generator, t: float,
             src: int, positions: np.ndarray, bits: int,
             dst_mask: np.ndarray | None = None) -> Transmission | None:
    """Start a packet from ``src`` at time t; None if src is still transmitting (half-duplex).

    The medium is shared: the packet reaches every modem within range after d / c and is
    recorded there (it occupies that modem's receiver, so it can collide with other packets and
    is heard by carrier sense), whoever it is addressed to. ``dst_mask`` is kept for callers
    that name addressees; it does not limit who hears the packet. Exactly n uniform draws are
    taken per accepted call, for determinism. O(n) numpy work per packet.
    """
    del dst_mask
    n = st.n
    if cfg.half_duplex and t < st.busy_until(src):
        return None
    draws = rng.random(n)
    dur = cfg.packet_duration(bits)
    d = np.hypot(positions[:, 0] - positions[src, 0], positions[:, 1] - positions[src, 1])
    hears = d <= cfg.range_max
    hears[src] = False
    a_start = t + d / cfg.sound_speed
    a_start[src] = np.inf
    a_end = a_start + dur
    ok = hears & (draws >= cfg.loss_probabilities(d))
    tx_id = st.next_id
    st.next_id += 1
    js = np.flatnonzero(hears)
    p = st.rx_ptr[js] % st.ring
    st.rx[js, p, 0] = a_start[js]
    st.rx[js, p, 1] = a_end[js]
    st.rx[js, p, 2] = tx_id
    st.rx_ptr[js] += 1
    p = st.tx_ptr[src] % st.ring
    st.tx[src, p] = (t, t + dur)
    st.tx_ptr[src] += 1
    return Transmission(tx_id, src, t, t + dur, a_start, a_end, ok, hears)


def loss_cause(cfg: AcousticConfig, st: AcousticState, tx: Transmission, dst: int) -> str | None:
    """Why ``dst`` did not decode ``tx`` (None: it did), decided at arrival end.

    ``range`` (out of range), ``noise`` (the loss draw: SNR model or fixed p_loss),
    ``half_duplex`` (dst was transmitting during the arrival), ``collision`` (another packet,
    addressed to dst or not, overlapped the arrival at dst).
    """
    if not tx.heard[dst]:
        return "range"
    a0, a1 = tx.arrive_start[dst], tx.arrive_end[dst]
    if cfg.half_duplex:
        tx_iv = st.tx[dst]
        if np.any((tx_iv[:, 0] < a1) & (tx_iv[:, 1] > a0)):
            return "half_duplex"
    if cfg.collisions:
        rx_iv = st.rx[dst]
        other = rx_iv[:, 2] != tx.tx_id
        if np.any(other & (rx_iv[:, 0] < a1) & (rx_iv[:, 1] > a0)):
            return "collision"
    if not tx.medium_ok[dst]:
        return "noise"
    return None


def delivered(cfg: AcousticConfig, st: AcousticState, tx: Transmission, dst: int) -> bool:
    """Decide at arrival end whether ``dst`` decoded ``tx`` (medium, half-duplex, collisions)."""
    return loss_cause(cfg, st, tx, dst) is None


def channel_access(st: AcousticState, rng: np.random.Generator, src: int, t: float,
                   dur: float, backoff: float, carrier_sense: bool = True,
                   backoff_max: float | None = None) -> float:
    """Start time of ``src``'s next packet of ``dur`` seconds, asked for at time t.

    CSMA with random back-off (docs/model.md §7.1): the modem waits until it has finished its
    own transmission, then a random delay uniform in [0, cw) with cw its back-off window
    (``backoff`` at first). With ``carrier_sense``, while the packet would overlap a reception
    at src (any packet src hears, with a guard of ``GUARD``), it defers past that reception
    plus a new random delay in [0, cw), cw doubling per deferral up to ``backoff_max``
    (default 8 backoff). :func:`access_result` adapts cw to the outcome. All draws come from
    ``rng``.
    """
    cw, cap = _window(st, src, backoff, backoff_max)
    start = max(t, st.busy_until(src)) + cw * rng.random()
    if not carrier_sense:
        return start
    rx = st.rx[src]
    for _ in range(4 * rx.shape[0] + 1):
        hit = (rx[:, 0] < start + dur + GUARD) & (rx[:, 1] > start - GUARD)
        if not hit.any():
            break
        cw = min(2.0 * cw, cap)
        start = float(rx[hit, 1].max()) + GUARD + cw * rng.random()
    return start


def access_result(st: AcousticState, src: int, ok: bool, backoff: float,
                  backoff_max: float | None = None) -> None:
    """Binary exponential back-off: src's window doubles after a packet its addressee did not
    decode (up to ``backoff_max``, default 8 backoff) and returns to ``backoff`` after one it
    did (the MAC is told the outcome, as a link-layer acknowledgement would)."""
    cw, cap = _window(st, src, backoff, backoff_max)
    st.cw[src] = backoff if ok else min(2.0 * cw, cap)


def _window(st: AcousticState, src: int, backoff: float,
            backoff_max: float | None) -> tuple[float, float]:
    """src's back-off window now (``backoff`` before its first outcome) and its cap (default
    8 backoff)."""
    cap = 8.0 * backoff if backoff_max is None else backoff_max
    return (st.cw[src] if st.cw[src] > 0.0 else backoff), cap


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
