"""Hybrid simulator of a formation of MEDUSA-class marine vehicles running a verified protocol.

Subpackages: ``vehicle`` (presets, 3-DOF dynamics, LQR yaw and surge control, paths, LOS/ILOS
guidance), ``team`` (consensus, event-triggered estimators, the compiled formation kernel),
``comms`` (acoustic and optical channels, the protocol runtime and its monitor), ``scenario``
(scenario files), ``run`` (simulate, run folders, plots, the animation, replays of
counterexamples), ``sweeps`` (sweep files, parallel
runs, results tables, reports) and ``cli`` (`hybrid simulate`, `replay`, `sweep`, `report`,
`list`, `envelope`).

    >>> from hybrid import load_scenario, simulate, metrics
    >>> run = simulate(load_scenario("example").with_overrides(duration=20.0))
    >>> m = metrics(run)
    >>> m["strategy"], m["completed"]
    ('acs', True)

Names are imported when first used, so that `import hybrid` (and `hybrid --help`) stays quick.
"""

from __future__ import annotations

from textio.lazy import lazy_exports

_WHERE = {
    "DEFAULT_PRESET": "hybrid.vehicle.presets", "PRESETS": "hybrid.vehicle.presets",
    "VehicleParams": "hybrid.vehicle.presets", "get_preset": "hybrid.vehicle.presets",
    "wrap_angle": "hybrid.numerics", "wrap_angles": "hybrid.numerics",
    "Scenario": "hybrid.scenario.loader", "load_scenario": "hybrid.scenario.loader",
    "builtin_scenarios": "hybrid.scenario.loader",
    "SimResult": "hybrid.run.simulate", "Simulation": "hybrid.run.simulate",
    "simulate": "hybrid.run.simulate",
    "metrics": "hybrid.run.outputs", "write_run": "hybrid.run.outputs",
    "DerivedEnvelope": "hybrid.scenario.bounds", "derive_envelope": "hybrid.scenario.bounds",
    "write_envelope": "hybrid.scenario.bounds",
    "write_animation": "hybrid.run.animation", "animation_data": "hybrid.run.animation",
    "load_trace": "hybrid.run.replay", "replay": "hybrid.run.replay",
    "Replay": "hybrid.run.replay", "ReplayTrace": "hybrid.run.replay",
    "Sweep": "hybrid.sweeps.spec", "load_sweep": "hybrid.sweeps.spec",
    "SweepOutcome": "hybrid.sweeps.runner", "run_sweep": "hybrid.sweeps.runner",
}
__all__ = sorted(_WHERE)


__getattr__, __dir__ = lazy_exports(globals(), _WHERE)
