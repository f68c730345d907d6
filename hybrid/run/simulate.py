"""The hybrid simulation: the compiled formation step interleaved with the protocol runtime.

Fixed step dt (RK4 in the formation kernel); discrete events only at step boundaries
t_k = k dt. At each boundary: (1) SCS self-estimators that crossed th are reset and raise
``threshold`` on all of the vehicle's link machines (latched until taken); (2) the runtime fires
every present protocol step; (3) a sample is recorded every ``sample_every``. The kernel then
runs uninterrupted until the next sample, the next timeout or packet arrival, or the first
estimator trigger that a machine is waiting for (ACS triggers of busy links are masked). While
a vehicle's optical modem is held (resource ``modem``) it is stepped one dt at a time: it points
at the neighbour's estimated position and scans beam positions around it (nested scan, the lower
id fast), and ``aligned`` is the optical link test with both modems' current angles.

Protocol effects on the continuous world: a message over a rendezvous (optical) channel is an
exchange of path parameters — ACS resets the link's four estimators, SCS resets the receiver's
estimate of the sender to what the sender announced when it triggered (delay-compensated).
Everything random draws from one ``numpy`` generator seeded by the scenario: same seed, same run.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from fsmspec import compile_network
from fsmspec.lang.model import Protocol
from fsmspec.semantics.network import Message, Step
from hybrid.comms.channels import (
    AcousticState,
    OpticalModems,
    access_result,
    channel_access,
    estimated_position,
    link_up,
    loss_cause,
    nested_scan_offset,
    pointing_angle,
    transmit,
)
from hybrid.comms.envelope import Envelope
from hybrid.comms.monitor import MonitorViolation, Violation
from hybrid.comms.runtime import Applied, Packet, ProtocolRuntime
from hybrid.scenario.loader import Scenario
from hybrid.team.estimators import EstimatorConfig
from hybrid.team.formation import NO_CURRENT, NZ, Z_SN, Formation, FormationConfig
from hybrid.vehicle.current import CurrentStream, current_rng

MODEM = "modem"


@dataclass(frozen=True, eq=False)
class SimResult:
    """Samples (index r, vehicle i), the applied protocol steps and run statistics."""

    scenario: Scenario
    net: object
    t: np.ndarray  # (m,)
    X: np.ndarray  # (m, n, 6)
    Z: np.ndarray  # (m, n, NZ)
    theta: np.ndarray  # (m, n) modem angle, body frame [rad]
    est: np.ndarray  # (m, n, n) est[r, i, j] = vehicle i's estimate of S_j (nan: no link)
    own: np.ndarray  # (m, n, n) vehicle i's self-estimator for link j (SCS: the single one)
    applied: tuple[Applied, ...]
    violation: Violation | None
    search_time: np.ndarray  # (n,) seconds pointing at a neighbour that points back (searching)
    comm_time: np.ndarray  # (n,) seconds with at least one link machine away from Idle
    acoustic_sent: np.ndarray  # (n,) packets emitted
    acoustic_lost: np.ndarray  # (n,) packets addressed to i that did not decode
    optical_sent: np.ndarray  # (n,) optical messages sent
    optical_received: np.ndarray
    blocked: dict[int, float]  # machines blocked at the end of the run -> since when
    steps: int
    wall_s: float
    interrupted: bool = False  # stopped early by Ctrl-C (run(interruptible=True) only)
    #: acoustic packets not decoded by their addressee, by cause (channels.loss_cause)
    acoustic_loss_causes: dict[str, int] = field(default_factory=dict)
    #: (m, 2) the ocean current (North, East) held from each sample time; None: constant
    current: np.ndarray | None = None
    #: the run checked against the protocol's declared timing (hybrid/comms/envelope.py)
    envelope: Envelope | None = None
    #: (m, n, 6) the navigation estimate [x, y, psi, u, v, r] (u, v over ground); None: ideal
    #: navigation (the vehicles read their true state). X and Z are the true state's.
    nav: np.ndarray | None = None


class Simulation:
    """One run of a scenario (build once, call :meth:`run` once)."""

    def __init__(self, scenario: Scenario, protocol: Protocol | None = None) -> None:
        sc = scenario
        self.sc = sc
        self.protocol = sc.protocol() if protocol is None else protocol
        self.net = compile_network(self.protocol, sc.graph)
        self.n = n = sc.n
        cfg = FormationConfig(
            paths=sc.lanes(), graph=sc.graph, params=tuple(v.params for v in sc.vehicles),
            consensus=sc.consensus, guidance=sc.guidance,
            estimators=EstimatorConfig(sc.strategy, rate=sc.consensus.nominal_rate, th=sc.th,
                                       delay_compensation=sc.delay_compensation),
            dt=sc.step, current=sc.current, surge_gain=sc.surge_gain, bryson=sc.bryson,
            sway_feedback=sc.sway_feedback, allocation=sc.allocation,
            navigation=sc.navigation, seed=sc.seed)
        self.form = Formation.build(cfg)
        self.fs = self.form.initial_state(s0=[v.s0 for v in sc.vehicles],
                                          speed=[v.speed for v in sc.vehicles])
        self.bank = self.fs.bank
        self.rate = sc.consensus.nominal_rate
        self.rng = np.random.default_rng(sc.seed)
        self.current = None if sc.current_variation is None else CurrentStream(
            sc.current_variation, sc.step, current_rng(sc.seed))
        self.ac = AcousticState(n)
        self.modems = OpticalModems(n)
        self.theta = self.modems.theta
        self.offsets = sc.optical.beam_offsets()
        self.machines = self.net.machines
        self.initial_control = [m.template.initial.name for m in self.machines]
        self.rendezvous = {c.name for c in self.net.channels if c.kind == "rendezvous"}
        self.latch = [False] * len(self.machines)
        self.snap = np.zeros((n, 2))  # SCS: (S announced, time) at the last trigger
        self.snap[:, 0] = self.fs.S
        self.has_modem = MODEM in self.protocol.resources
        self.target = [-1] * n
        self.fast = [False] * n  # this modem sweeps (responder); else it steps (initiator)
        self.aligned_states = [{tr.src for tr in m.template.transitions
                                if tr.trigger.kind == "input" and tr.trigger.name == "aligned"}
                               for m in self.machines]
        self.acquired = np.zeros(n)
        self.search_since = np.full(n, np.nan)  # both modems of a link held for each other
        self.busy_since = np.full(n, np.nan)
        self.search_time = np.zeros(n)
        self.comm_time = np.zeros(n)
        self.ac_sent = np.zeros(n, dtype=np.int64)
        self.ac_lost = np.zeros(n, dtype=np.int64)
        self.opt_sent = np.zeros(n, dtype=np.int64)
        self.opt_recv = np.zeros(n, dtype=np.int64)
        self._decided: dict[int, bool] = {}
        self.loss_causes: dict[str, int] = {}
        self.envelope = Envelope(self.protocol, self.net, sc.step)
        self.runtime = ProtocolRuntime(self.net, self, self.rng, expiry=sc.inbox_expiry,
                                       envelope=self.envelope)
        self.blocked_since: dict[int, float] = {}
        self._tracked = -1
        self._mask_key: tuple | None = None
        self._own_masked = self.bank.own

    # ---- World interface for the runtime ----------------------------------------------------
    def input_present(self, machine: int, name: str, t: float) -> bool:
        m = self.machines[machine]
        v, p = m.vehicle, m.peer
        if name == "threshold":
            if self.sc.strategy == "scs":
                return self.latch[machine]
            S = self.fs.Z[v, Z_SN]
            peers = self.net.neighbours[v] if p is None else (p,)
            return any(abs(self.bank.own[v, q] + self.rate * t - S) > self.sc.th for q in peers)
        if name == "aligned" and p is not None:
            X, o = self.fs.X, self.sc.optical
            return bool(link_up(X[v, 0], X[v, 1], X[v, 2], self.theta[v], X[p, 0], X[p, 1],
                                X[p, 2], self.theta[p], o.range_max, o.half_aperture))
        return False

    def transmit(self, msg: Message, t: float) -> Packet:
        """Send ``msg`` as one acoustic packet: CSMA access with random back-off, then the
        shared medium (every modem in range hears it; docs/model.md §7.1)."""
        src, dst = msg.src, msg.dst
        ac = self.sc.acoustic
        dur = ac.packet_duration(self.sc.packet_bits)
        start = channel_access(self.ac, self.rng, src, t, dur, self.sc.backoff,
                               self.sc.carrier_sense, self.sc.backoff_max)
        tx = transmit(ac, self.ac, self.rng, start, src, self.fs.X[:, :2], self.sc.packet_bits)
        assert tx is not None
        self.ac_sent[src] += 1
        return Packet(float(tx.arrive_end[dst]), (tx, dst))

    def delivered(self, packet: Packet) -> bool:
        tx, dst = packet.token  # type: ignore[misc]
        key = tx.tx_id * self.n + dst
        if key not in self._decided:
            cause = loss_cause(self.sc.acoustic, self.ac, tx, dst)
            ok = cause is None
            self._decided[key] = ok
            self.ac_lost[dst] += not ok
            if cause is not None:
                self.loss_causes[cause] = self.loss_causes.get(cause, 0) + 1
            access_result(self.ac, tx.src, ok, self.sc.backoff, self.sc.backoff_max)
        return self._decided[key]

    def on_step(self, step: Step, t: float) -> None:
        if step.cause == "input" and step.input == "threshold":
            self.latch[step.moves[0].machine] = False
        S = self.fs.Z[:, Z_SN]
        for msg in step.sent:
            if msg.channel not in self.rendezvous:
                continue
            i, j = msg.src, msg.dst
            self.opt_sent[i] += 1
            self.opt_recv[j] += 1
            if self.sc.strategy == "acs":
                self.bank.acs_exchange(i, j, float(S[i]), float(S[j]), t, t)
            else:
                self.bank.receive(j, i, float(self.snap[i, 0]), float(self.snap[i, 1]), t)

    # ---- the loop ---------------------------------------------------------------------------
    def _boundary(self, t: float) -> None:
        if self.sc.strategy == "scs":
            S = self.fs.Z[:, Z_SN]
            err = np.abs(self.bank.own[:, 0] + self.rate * t - S)
            for i in np.flatnonzero(err > self.sc.th):
                self.bank.scs_send(int(i), float(S[i]), t)
                self.snap[i] = (S[i], t)
                for m in self.net.machines_of(int(i)):
                    self.latch[m] = True
        self.runtime.resolve(t)
        if self.runtime.version != self._tracked:
            self._track(t)
            self._tracked = self.runtime.version

    def _track(self, t: float) -> None:
        """Modem targets, search and communication time after the discrete steps at t."""
        rt = self.runtime
        blocked = set(rt.blocked())
        for m in list(self.blocked_since):
            if m not in blocked:
                del self.blocked_since[m]
        for m in blocked:
            self.blocked_since.setdefault(m, t)
        for v in range(self.n):
            target = -1
            if self.has_modem:
                o = rt.owner(v, MODEM)
                if o is not None and self.machines[o].peer is not None:
                    target = int(self.machines[o].peer)  # type: ignore[arg-type]
                    self.fast[v] = rt.control(o) not in self.aligned_states[o]
            if target != self.target[v]:
                self.target[v] = target
                self.acquired[v] = t
                self.modems.start_search(v)
        for v in range(self.n):
            p = self.target[v]
            searching = p >= 0 and self.target[p] == v
            if searching and math.isnan(self.search_since[v]):
                self.search_since[v] = t
            elif not searching and not math.isnan(self.search_since[v]):
                self.search_time[v] += t - self.search_since[v]
                self.search_since[v] = np.nan
            busy = any(rt.control(m) != self.initial_control[m] for m in self.net.machines_of(v))
            if busy and math.isnan(self.busy_since[v]):
                self.busy_since[v] = t
            elif not busy and not math.isnan(self.busy_since[v]):
                self.comm_time[v] += t - self.busy_since[v]
                self.busy_since[v] = np.nan

    def _mask(self, awaiting: frozenset[int]) -> np.ndarray:
        """ACS: self-estimators of links whose machine cannot take ``threshold`` now are nan."""
        if self.sc.strategy != "acs":
            return self.bank.own
        own = self.bank.own.copy()
        for m in self.machines:
            if m.index not in awaiting:
                peers = self.net.neighbours[m.vehicle] if m.peer is None else (m.peer,)
                for q in peers:
                    own[m.vehicle, q] = np.nan
        return own

    def _modems(self, t: float) -> None:
        """Advance every held modem one step: point at the estimate, scan around it.

        The responder (its machine awaits no ``aligned`` input) sweeps the search arc back and
        forth at the rotation rate: its estimate of the initiator is the one that crossed th.
        The initiator steps through the beam positions (centre first), one per ``dwell``.
        """
        o, X, dt = self.sc.optical, self.fs.XN, self.sc.step  # pointing from the estimate
        K_sn = self.sc.consensus.K_sn
        for v in range(self.n):
            p = self.target[v]
            if p < 0:
                continue
            s_hat = self.bank.nbr[v, p] + self.rate * t
            xh, yh = estimated_position(self.form.seg[p], self.form.meta[p], s_hat, K_sn)
            point = pointing_angle(X[v, 0], X[v, 1], X[v, 2], xh, yh)
            if self.fast[v]:
                self.modems.step(o, v, point, dt, True)
            else:
                off = nested_scan_offset(t - self.acquired[v], self.sc.dwell, self.offsets, 0)
                self.modems.step(o, v, point + off, dt, False)

    def run(self, interruptible: bool = False) -> SimResult:
        """Simulate to the end, to a monitor violation or, when ``interruptible``, to a
        KeyboardInterrupt (the samples so far are kept and ``interrupted`` is set)."""
        sc, form, fs, bank = self.sc, self.form, self.fs, self.bank
        dt = sc.step
        total = int(round(sc.duration / dt))
        every = max(1, int(round(sc.sample_every / dt)))
        m = total // every + 1
        n = self.n
        rec_t = np.zeros(m)
        rec_X = np.zeros((m, n, 6))
        rec_Z = np.zeros((m, n, NZ))
        rec_theta = np.zeros((m, n))
        rec_est = np.full((m, n, n), np.nan)
        rec_own = np.full((m, n, n), np.nan)
        cur = self.current
        rec_vc = None if cur is None else np.zeros((m, 2))
        rec_nav = None if fs.noise is None else np.zeros((m, n, 6))
        link = form.A != 0.0
        r = 0
        violation = None
        interrupted = False
        wall = time.perf_counter()
        try:
            while True:
                k = fs.k
                t = k * dt
                self._boundary(t)
                if k % every == 0:
                    rec_t[r], rec_X[r], rec_theta[r] = t, fs.X, self.theta
                    rec_Z[r] = form.true_outputs(fs)
                    if rec_nav is not None:
                        rec_nav[r] = fs.XN
                    rec_est[r][link] = (bank.nbr + self.rate * t)[link]
                    own = bank.own if sc.strategy == "acs" else np.repeat(bank.own, n, axis=1)
                    rec_own[r][link] = (own + self.rate * t)[link]
                    if rec_vc is not None:
                        rec_vc[r] = cur.window(k, 1)[0]  # type: ignore[union-attr]
                    r += 1
                if k >= total:
                    break
                outlook = self.runtime.outlook(t)
                awaiting = outlook.awaiting.get("threshold", frozenset())
                if awaiting != self._mask_key:
                    self._own_masked, self._mask_key = self._mask(awaiting), awaiting
                own = self._own_masked if sc.strategy == "acs" else bank.own
                stop = min(total, (k // every + 1) * every)
                if outlook.next_time < math.inf:
                    stop = min(stop, max(k + 1, math.ceil(outlook.next_time / dt - 1e-6)))
                searching = any(p >= 0 for p in self.target)
                if searching:
                    stop = k + 1
                VC = NO_CURRENT if cur is None else cur.window(k, stop - k)
                if form.advance(fs, stop - k, True, own, VC) == 0:
                    form.advance(fs, 1, False, own, VC)
                if searching:
                    self._modems(fs.k * dt)
        except MonitorViolation as exc:
            violation = exc.violation
        except KeyboardInterrupt:
            if not interruptible:
                raise
            interrupted = True
        wall = time.perf_counter() - wall
        t_end = fs.k * dt
        self.envelope.finish(t_end, self.runtime.entered)
        for v in range(n):  # close open intervals
            if not math.isnan(self.search_since[v]):
                self.search_time[v] += t_end - self.search_since[v]
            if not math.isnan(self.busy_since[v]):
                self.comm_time[v] += t_end - self.busy_since[v]
        return SimResult(sc, self.net, rec_t[:r], rec_X[:r], rec_Z[:r], rec_theta[:r],
                         rec_est[:r], rec_own[:r], tuple(self.runtime.applied), violation,
                         self.search_time, self.comm_time, self.ac_sent, self.ac_lost,
                         self.opt_sent, self.opt_recv, dict(self.blocked_since), fs.k, wall,
                         interrupted, dict(sorted(self.loss_causes.items())),
                         None if rec_vc is None else rec_vc[:r], self.envelope,
                         None if rec_nav is None else rec_nav[:r])


def simulate(scenario: Scenario, protocol: Protocol | None = None,
             interruptible: bool = False) -> SimResult:
    """Run a scenario once and return its samples, protocol steps and statistics; with
    ``interruptible`` a Ctrl-C ends the run early instead of raising (``hybrid simulate``)."""
    return Simulation(scenario, protocol).run(interruptible)
