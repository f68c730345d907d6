"""Runs of the network as data: the states of a counterexample and the steps between them.

A trace from the checker is a sequence of global states; each consecutive pair is matched to the
step of the network that connects them (the first in the network's deterministic order), so what
is shown of a trace is exactly what the successor relation did.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only: a trace is made without importing the network's kernel
    from fsmspec.semantics.network import Network, State, Step


@dataclass(frozen=True)
class Trace:
    """A counterexample: states s0..sk and the steps between them."""

    states: tuple[State, ...]
    steps: tuple[Step, ...]

    def __len__(self) -> int:
        return len(self.steps)


def label_trace(net: Network, states: Sequence[State]) -> Trace:
    """Recover the step between each pair of consecutive states."""
    steps = []
    for a, b in zip(states, states[1:], strict=False):
        step = next((st for st, target in net.successors(a) if target == b), None)
        if step is None:
            raise ValueError("the trace does not follow the network's successor relation")
        steps.append(step)
    return Trace(tuple(states), tuple(steps))
