"""The continuous layer of the hybrid simulator: one compiled step for a whole formation.

Per fixed step dt, for every vehicle: closest point on its own lane (local search from the
previous parameter), cross-track error, LOS/ILOS heading reference, consensus surge reference
from the estimates of its neighbours, LQR yaw moment and surge force, thruster allocation with
saturation, and one RK4 step of the 3-DOF dynamics with the thrusters' commands held (the
thrusters' lag integrated with it, their delay a ring buffer in the thruster state TH).
After the step the outputs (path parameter S, errors) and the estimator triggers are
refreshed, so the state is always consistent at the current time t = k dt.

The discrete layer (protocol runtime, channels) is stepped by the simulator between calls; it
mutates the :class:`~hybrid.team.estimators.EstimatorBank` arrays in place.  ``advance`` can run
many steps in one compiled call and stop at the first step where an estimator trigger fires.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from hybrid.numerics import jit
from hybrid.team.consensus import ConsensusParams, adjacency_matrix, consensus_speeds
from hybrid.team.estimators import EST_EXACT, EstimatorBank, EstimatorConfig, compute_triggers
from hybrid.vehicle.control import (
    DEFAULT_SURGE_GAIN,
    DEFAULT_V_MAX,
    YawLQR,
    design_yaw_lqr,
    surge_force,
    yaw_moment,
)
from hybrid.vehicle.dynamics import (
    ALLOC_CLIP,
    ALLOC_YAW_PRIORITY,
    allocate,
    thruster_state,
    thruster_step,
)
from hybrid.vehicle.guidance import GuidanceParams, cross_track_error, guidance
from hybrid.vehicle.navigation import (
    Navigation,
    NoiseStream,
    navigation_rng,
    navigation_step,
    start_filter,
)
from hybrid.vehicle.paths import (
    SRS,
    Path,
    abreast,
    find_segment,
    pack_paths,
    path_pose,
    project_window,
)
from hybrid.vehicle.presets import FAROL, P_ARM, P_FMAX, VehicleParams, pack_params

# Columns of the per-vehicle auxiliary array Z.
Z_S, Z_YINT, Z_FPS, Z_FSB, Z_UREF, Z_PSIREF, Z_YE, Z_SN, Z_ALPHA, Z_UFF = range(10)
NZ = 10
# Columns of the per-vehicle controller-gain array C.
C_KV, C_KR, C_KPSI, C_KSURGE = range(4)
# Entries of the global parameter vector G.
(G_DT, G_UF, G_KU, G_KSN, G_UMIN, G_UMAX, G_FORM, G_DELTA, G_SIGMA, G_GMODE, G_WBACK,
 G_WAHEAD, G_ALLOC, G_VCX, G_VCY, G_EST, G_RATE, G_TH, G_LANEFF) = range(19)
NG = 19
_ALLOC = {"yaw_priority": ALLOC_YAW_PRIORITY, "clip": ALLOC_CLIP}
NO_CURRENT = np.zeros((0, 2))  # formation_kernel's VC for a constant current
NO_NOISE = np.zeros((0, 0, 0))  # formation_kernel's W with ideal navigation


@jit
def update_outputs(X: np.ndarray, Z: np.ndarray, G: np.ndarray, seg: np.ndarray,
                   meta: np.ndarray) -> None:
    """Project every vehicle on its lane near its previous parameter; refresh Z outputs."""
    back = G[G_WBACK]
    ahead = G[G_WAHEAD]
    for i in range(X.shape[0]):
        s_prev = Z[i, Z_S]
        s, _ = project_window(seg[i], meta[i], X[i, 0], X[i, 1], s_prev - back, s_prev + ahead)
        xp, yp, alpha, _ = path_pose(seg[i], meta[i], s)
        Z[i, Z_S] = s
        Z[i, Z_ALPHA] = alpha
        Z[i, Z_YE] = cross_track_error(X[i, 0], X[i, 1], xp, yp, alpha)
        Z[i, Z_SN] = abreast(seg[i], meta[i], s) / G[G_KSN]
        ff = G[G_UF]
        if G[G_LANEFF] != 0.0:  # inner lanes are shorter: slow down by ds / ds_ref
            sl = s
            if meta[i, 2] != 0.0:
                sl = s - np.floor(s / meta[i, 1]) * meta[i, 1]
            k = find_segment(seg[i], int(meta[i, 0]), sl)
            ff = ff / seg[i, k, SRS]
        Z[i, Z_UFF] = ff


@jit
def formation_kernel(X: np.ndarray, Z: np.ndarray, P: np.ndarray, C: np.ndarray, G: np.ndarray,
                     seg: np.ndarray, meta: np.ndarray, A: np.ndarray, nbr: np.ndarray,
                     own: np.ndarray, trig: np.ndarray, work: np.ndarray, TH: np.ndarray,
                     k0: int, n_steps: int, stop_on_trigger: bool,
                     VC: np.ndarray, XN: np.ndarray, NS: np.ndarray, NQ: np.ndarray,
                     W: np.ndarray) -> int:
    """Advance up to ``n_steps`` steps from step index ``k0``; returns the steps taken.

    Entry assumption: Z outputs are current for the estimate XN at t = k0 dt.  With
    ``stop_on_trigger`` the call returns as soon as an estimator trigger is set at the current
    time (possibly 0 steps). ``VC`` (m, 2): a time-varying ocean current, row ``k - k0`` held
    over step k (it must cover steps k0 .. k0 + n_steps - 1); empty (``NO_CURRENT``): the
    constant G[G_VCX], G[G_VCY]. Controllers and outputs read ``XN``, the navigation estimate
    (hybrid.vehicle.navigation), the dynamics ``X``: with ideal navigation (``NQ`` empty) XN is
    X itself; otherwise every step runs the filters with sensor normals ``W[k - k0]``.
    """
    n = X.shape[0]
    dt = G[G_DT]
    est = int(G[G_EST])
    rate = G[G_RATE]
    th = G[G_TH]
    vcx = G[G_VCX]
    vcy = G[G_VCY]
    gmode = int(G[G_GMODE])
    alloc_mode = int(G[G_ALLOC])
    S = work[:, n]
    u_ref = work[:, n + 1]
    u_ff = work[:, n + 2]
    S_hat = work[:, :n]
    t = k0 * dt
    if est != EST_EXACT:
        if compute_triggers(est, own, A, Z[:, Z_SN], rate, t, th, trig) and stop_on_trigger:
            return 0
    varying = VC.shape[0] > 0
    filtered = NQ.shape[0] > 0
    for k in range(n_steps):
        t = (k0 + k) * dt
        if varying:
            vcx = VC[k, 0]
            vcy = VC[k, 1]
        for i in range(n):
            S[i] = Z[i, Z_SN]
            u_ff[i] = Z[i, Z_UFF]
        for i in range(n):
            for j in range(n):
                S_hat[i, j] = S[j] if est == EST_EXACT else nbr[i, j] + rate * t
        consensus_speeds(S, S_hat, A, u_ff, G[G_KU], G[G_KSN], G[G_UMIN], G[G_UMAX],
                         int(G[G_FORM]), u_ref)
        for i in range(n):
            psi_ref, y_int = guidance(gmode, Z[i, Z_ALPHA], Z[i, Z_YE], Z[i, Z_YINT],
                                      G[G_DELTA], G[G_SIGMA], dt)
            tau_r = yaw_moment(C[i, C_KV], C[i, C_KR], C[i, C_KPSI], XN[i, 4], XN[i, 5],
                               XN[i, 2], psi_ref)
            p = P[i]
            tau_u = surge_force(C[i, C_KSURGE], p[0], -p[5], -p[4], XN[i, 3], u_ref[i], 0.0)
            f_ps, f_sb = allocate(tau_u, tau_r, p[P_ARM], p[P_FMAX], alloc_mode)
            thruster_step(X, i, TH, f_ps, f_sb, p, vcx, vcy, dt, k0 + k)
            Z[i, Z_YINT] = y_int
            Z[i, Z_PSIREF] = psi_ref
            Z[i, Z_UREF] = u_ref[i]
            Z[i, Z_FPS] = f_ps
            Z[i, Z_FSB] = f_sb
        if filtered:
            navigation_step(X, XN, NS, NQ, W, k, k0 + k, vcx, vcy, dt)
        update_outputs(XN, Z, G, seg, meta)
        if est != EST_EXACT:
            fired = compute_triggers(est, own, A, Z[:, Z_SN], rate, t + dt, th, trig)
            if fired and stop_on_trigger:
                return k + 1
    return n_steps


@dataclass(frozen=True, eq=False)
class FormationConfig:
    """Everything that defines the continuous layer of a formation (SI units, radians)."""

    paths: tuple[Path, ...]
    graph: nx.Graph | None = None  # None: complete graph
    params: VehicleParams | tuple[VehicleParams, ...] = FAROL
    consensus: ConsensusParams = field(default_factory=ConsensusParams)
    guidance: GuidanceParams = field(default_factory=GuidanceParams)
    estimators: EstimatorConfig = field(default_factory=lambda: EstimatorConfig("exact"))
    dt: float = 0.01
    current: tuple[float, float] = (0.0, 0.0)
    surge_gain: float = DEFAULT_SURGE_GAIN
    # r_max, psi_max None: each vehicle's default (instant or lagged thrusters, control.py)
    bryson: tuple[float, float | None, float | None] = (DEFAULT_V_MAX, None, None)
    sway_feedback: bool = False
    allocation: str = "yaw_priority"
    lane_feedforward: bool = True
    navigation: Navigation | None = None  # None: the controllers read the true state
    seed: int = 1  # the sensors' noise (navigation_rng)


@dataclass
class FormationState:
    """Mutable state: vehicles X (n, 6), auxiliaries Z (n, NZ), estimators, step counter k,
    thruster states TH (applied forces, then the delay buffer; dynamics.thruster_state), and
    the navigation estimate XN (n, 6) with its filter states NS and sensor noise (XN is X
    itself with ideal navigation). Z's outputs are those of XN, what the vehicles believe;
    :meth:`Formation.true_outputs` gives the true ones. Z's F_ps, F_sb columns are the
    commanded (allocated) forces, TH[:, 0:2] the applied ones."""

    X: np.ndarray
    Z: np.ndarray
    bank: EstimatorBank
    work: np.ndarray
    k: int = 0
    dt: float = 0.01
    TH: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    XN: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    NS: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    noise: NoiseStream | None = None

    @property
    def t(self) -> float:
        return self.k * self.dt

    @property
    def S(self) -> np.ndarray:
        """Normalised path parameters (abreast coordinate / K_sn), a copy."""
        return self.Z[:, Z_SN].copy()

    @property
    def cross_track(self) -> np.ndarray:
        return self.Z[:, Z_YE].copy()


@dataclass(frozen=True, eq=False)
class Formation:
    """Compiled arrays of a :class:`FormationConfig`; steps a :class:`FormationState`."""

    config: FormationConfig
    P: np.ndarray
    C: np.ndarray
    G: np.ndarray
    seg: np.ndarray
    meta: np.ndarray
    A: np.ndarray
    yaw: tuple[YawLQR, ...]
    NQ: np.ndarray  # navigation.Navigation.packed (empty: ideal navigation)

    @classmethod
    def build(cls, config: FormationConfig) -> Formation:
        n = len(config.paths)
        if n == 0:
            raise ValueError("a formation needs at least one path")
        graph = nx.complete_graph(n) if config.graph is None else config.graph
        plist = (config.params,) * n if isinstance(config.params, VehicleParams) else config.params
        cp, gp, ec = config.consensus, config.guidance, config.estimators
        yaw = tuple(
            design_yaw_lqr(p, cp.u_f, *config.bryson, sway_feedback=config.sway_feedback)
            for p in plist
        )
        C = np.array([[y.K[0], y.K[1], y.K[2], config.surge_gain] for y in yaw])
        G = np.zeros(NG)
        G[G_DT], G[G_UF], G[G_KU], G[G_KSN] = config.dt, cp.u_f, cp.K_u, cp.K_sn
        G[G_UMIN], G[G_UMAX], G[G_FORM] = cp.u_min, cp.u_max, cp.form_code
        G[G_DELTA], G[G_SIGMA], G[G_GMODE] = gp.delta, gp.sigma, gp.mode_code
        G[G_WBACK], G[G_WAHEAD] = gp.window_back, gp.window_ahead
        G[G_ALLOC] = _ALLOC[config.allocation]
        G[G_VCX], G[G_VCY] = config.current
        G[G_EST], G[G_RATE], G[G_TH] = ec.code, ec.rate, ec.th
        G[G_LANEFF] = float(config.lane_feedforward)
        nav = config.navigation
        NQ = np.zeros(0) if nav is None else nav.packed(config.dt)
        seg, meta = pack_paths(config.paths)
        return cls(config, pack_params(list(plist), n), C, G, seg, meta,
                   adjacency_matrix(graph, n), yaw, NQ)

    @property
    def n(self) -> int:
        return int(self.A.shape[0])

    def initial_state(self, X0: np.ndarray | None = None, s0: Sequence[float] | None = None,
                      speed: float | Sequence[float] | None = None) -> FormationState:
        """State at t = 0: given X0, or each vehicle on its lane at s0 (default 0) at speed
        (one for all or one each; default u_f). The thrusters hold each vehicle's cruise thrust
        and the navigation estimate starts from the true state."""
        n = self.n
        u = [self.config.consensus.u_f] * n if speed is None else \
            [float(speed)] * n if isinstance(speed, float | int) else [float(v) for v in speed]
        Z = np.zeros((n, NZ))
        if X0 is None:
            X = np.zeros((n, 6))
            for i, p in enumerate(self.config.paths):
                s = 0.0 if s0 is None else float(s0[i])
                x, y, a, _ = p.pose(s)
                X[i, :4] = (x, y, a, u[i])
                Z[i, Z_S] = s
        else:
            X = np.array(X0, dtype=float, copy=True)
            for i, p in enumerate(self.config.paths):
                Z[i, Z_S] = p.project(X[i, 0], X[i, 1]) if s0 is None else float(s0[i])
        bank = EstimatorBank(self.config.estimators, self.A)
        state = FormationState(X, Z, bank, np.zeros((n, n + 3)), 0, self.config.dt,
                               self.cruise_thrusters(X))
        nav = self.config.navigation
        if nav is None:
            state.XN = state.X
        else:
            state.XN, state.NS = start_filter(state.X, nav, self.config.current)
            state.noise = NoiseStream(n, navigation_rng(self.config.seed))
        self.refresh(state)
        bank.initialize(state.S, 0.0)
        return state

    def cruise_thrusters(self, X: np.ndarray) -> np.ndarray:
        """Thruster states of vehicles cruising straight at their surge X[:, 3] before t = 0."""
        thrust = np.zeros((self.n, 2))
        for i in range(self.n):
            p, u = self.P[i], float(X[i, 3])
            tau_u = surge_force(self.C[i, C_KSURGE], p[0], -p[5], -p[4], u, u, 0.0)
            thrust[i] = allocate(tau_u, 0.0, p[P_ARM], p[P_FMAX], int(self.G[G_ALLOC]))
        return thruster_state(self.P, self.config.dt, thrust)

    def refresh(self, state: FormationState) -> None:
        """Recompute outputs (of the estimate XN) after the state was changed from outside."""
        update_outputs(state.XN, state.Z, self.G, self.seg, self.meta)

    def true_outputs(self, state: FormationState) -> np.ndarray:
        """A copy of Z with the outputs (s, S, y_e, ...) of the true state instead of the
        estimate's; the lane search starts from the estimate's parameter."""
        Z = state.Z.copy()
        if state.XN is not state.X:
            update_outputs(state.X, Z, self.G, self.seg, self.meta)
        return Z

    def advance(self, state: FormationState, n_steps: int = 1,
                stop_on_trigger: bool = False, own: np.ndarray | None = None,
                VC: np.ndarray = NO_CURRENT) -> int:
        """Advance ``state`` by up to ``n_steps``; returns steps taken (see the kernel).
        ``own``: the self-estimators to trigger on (default the bank's), ``VC`` the current."""
        b = state.bank
        W = NO_NOISE if state.noise is None else state.noise.window(state.k, n_steps)
        done = formation_kernel(state.X, state.Z, self.P, self.C, self.G, self.seg, self.meta,
                                self.A, b.nbr, b.own if own is None else own, b.trig,
                                state.work, state.TH, state.k, n_steps, stop_on_trigger, VC,
                                state.XN, state.NS, self.NQ, W)
        state.k += done
        return done

    def record(self, state: FormationState, duration: float, every: int = 1) -> dict:
        """Run ``duration`` seconds (no event handling) and return sampled time series."""
        steps = int(round(duration / self.config.dt))
        m = steps // every + 1
        out = {"t": np.empty(m), "X": np.empty((m, self.n, 6)), "Z": np.empty((m, self.n, NZ))}
        out["t"][0], out["X"][0], out["Z"][0] = state.t, state.X, state.Z
        for r in range(1, m):
            self.advance(state, every)
            out["t"][r], out["X"][r], out["Z"][r] = state.t, state.X, state.Z
        return out
