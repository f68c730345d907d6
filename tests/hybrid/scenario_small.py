"""A short SCS formation run used to compare compiled and pure-Python kernels bit for bit.

Run as a script it prints the final arrays as hex floats (one per line) on stdout.
"""

from __future__ import annotations

import sys

import numpy as np

from hybrid.team.consensus import ConsensusParams
from hybrid.team.estimators import EstimatorConfig
from hybrid.team.formation import Formation, FormationConfig
from hybrid.vehicle import paths as P
from hybrid.vehicle.guidance import GuidanceParams


def run(steps: int = 400) -> np.ndarray:
    """Three vehicles on IST-trial lanes from an unsynchronised start, SCS with instant comms."""
    lanes = tuple(P.formation_paths(P.race_track(30.0, 12.0), [0.0, -5.0, 5.0]))
    cfg = FormationConfig(paths=lanes, consensus=ConsensusParams(K_u=0.3),
                          estimators=EstimatorConfig("scs", rate=0.5 / 110.0, th=0.002),
                          guidance=GuidanceParams(mode="ilos"), current=(0.03, -0.02))
    f = Formation.build(cfg)
    X0 = np.array([[0.0, 1.0, 0.1, 0.3, 0.0, 0.0], [2.0, -6.0, -0.1, 0.5, 0.0, 0.0],
                   [-1.0, 4.0, 0.0, 0.6, 0.0, 0.0]])
    st = f.initial_state(X0=X0)
    while st.k < steps:
        f.advance(st, steps - st.k, stop_on_trigger=True)
        for i in np.flatnonzero(st.bank.trig[:, 0]):
            st.bank.scs_broadcast_instant(int(i), float(st.S[i]), st.t)
    return np.concatenate([st.X.ravel(), st.Z.ravel(), st.bank.nbr.ravel(), st.bank.own.ravel()])


if __name__ == "__main__":
    sys.stdout.write("\n".join(float(v).hex() for v in run()) + "\n")
