"""A slowly varying ocean current: a first-order Gauss–Markov process per component.

Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control* (Wiley, 2011), §8.3: each
inertial component (North, East) follows

    dV/dt = -(V - mean) / tau + w,   w white noise,

whose stationary standard deviation is ``sigma`` and whose autocorrelation is
``sigma^2 exp(-|lag| / tau)`` (correlation time ``tau``).  It is discretised exactly at the
simulation step dt (no discretisation error in the statistics):

    V_{k+1} = mean + a (V_k - mean) + b n_k,   a = exp(-dt / tau),  b = sigma sqrt(1 - a^2),

with n_k independent standard normals; V_0 is drawn from the stationary law, mean + sigma n.
The current is held over each step [t_k, t_{k+1}) (the dynamics' RK4 step sees V_k).

The normals come from a generator spawned from the run's seed (:func:`current_rng`), not the
run's own generator, so that a seed gives the same current whatever the protocol does and the
acoustic channel's draws are those of the same scenario with a constant current.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from hybrid.numerics import jit

CHUNK = 4096  # steps generated at a time by a StepStream (memory bounded for long runs)


@dataclass(frozen=True)
class GaussMarkovCurrent:
    """Per component: mean (North, East) [m/s], stationary std sigma [m/s], tau [s]."""

    mean: tuple[float, float]
    sigma: float
    tau: float

    def coefficients(self, dt: float) -> tuple[float, float]:
        """(a, b) of the exact discretisation at step ``dt``."""
        a = math.exp(-dt / self.tau)
        return a, self.sigma * math.sqrt(max(0.0, 1.0 - a * a))

    def series(self, rng: np.random.Generator, dt: float, n: int) -> np.ndarray:
        """(n, 2) samples V_0 .. V_{n-1} at step ``dt`` (a stationary start)."""
        stream = CurrentStream(self, dt, rng)
        return stream.window(0, n).copy()


@jit
def gauss_markov_fill(v0x: float, v0y: float, mx: float, my: float, a: float, b: float,
                      noise: np.ndarray, out: np.ndarray) -> None:
    """out[j] = mean + a (out[j-1] - mean) + b noise[j], out[-1] being (v0x, v0y)."""
    px = v0x
    py = v0y
    for j in range(out.shape[0]):
        px = mx + a * (px - mx) + b * noise[j, 0]
        py = my + a * (py - my) + b * noise[j, 1]
        out[j, 0] = px
        out[j, 1] = py


def current_rng(seed: int) -> np.random.Generator:
    """The current's generator: the first child of the run's seed sequence."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])


class StepStream(ABC):
    """Per-step rows generated in chunks: :meth:`window` gives the rows of steps
    ``k .. k + n - 1``, the same values whatever the windows asked for (one sequential draw;
    skipped steps are drawn too). Subclasses say how the next rows are made (:meth:`more`)."""

    def __init__(self, first: np.ndarray) -> None:
        self.buf = first  # rows from step `base` on
        self.base = 0

    @abstractmethod
    def more(self, count: int) -> np.ndarray:
        """The ``count`` rows that follow ``self.buf``'s last."""

    def window(self, k: int, n: int) -> np.ndarray:
        """Rows for steps k .. k + n - 1 (k at or after the previous window's start)."""
        if k < self.base:
            raise ValueError(f"step {k} is before the stream's window at {self.base}")
        end = self.base + self.buf.shape[0]
        if k + n > end:
            new = self.more(max(k + n - end, CHUNK))
            self.buf = np.concatenate([self.buf, new])[k - self.base:]
            self.base = k
        return self.buf[k - self.base:k - self.base + n]


class CurrentStream(StepStream):
    """The current step by step, generated in chunks (:class:`StepStream`)."""

    def __init__(self, model: GaussMarkovCurrent, dt: float, rng: np.random.Generator) -> None:
        self.model = model
        self.rng = rng
        self.a, self.b = model.coefficients(dt)
        m = model.mean
        first = rng.standard_normal(2)
        super().__init__(np.array([[m[0] + model.sigma * first[0],
                                    m[1] + model.sigma * first[1]]]))

    def more(self, count: int) -> np.ndarray:
        noise = self.rng.standard_normal((count, 2))
        new = np.empty((count, 2))
        last = self.buf[-1]
        m = self.model.mean
        gauss_markov_fill(float(last[0]), float(last[1]), float(m[0]), float(m[1]),
                          self.a, self.b, noise, new)
        return new
