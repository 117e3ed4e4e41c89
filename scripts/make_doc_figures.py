"""Figures of the documentation site (``docs/img/``), from the packaged scenarios.

* ``drone_runs.png`` — three closed-loop drone runs (K = 0.05, T_max = 5): altitude, velocity
  and input panels with the trigger instants (``stmpc plot --state z,vz --inputs``).
* ``drone_sets_t3.png``, ``drone_sets_t10.png``, ``drone_sets_t14.png`` — the robust feasible
  sets of the drone at t = 3, 10 and 14 with the belief of the first of those runs
  (``stmpc plot-sets drone --t T --run ...``).
* ``planar_sets_t6.png`` — the planar double integrator's feasible sets at t = 6 projected onto
  the position plane, with one run's belief.

Deterministic (seeded runs). Example::

    python scripts/make_doc_figures.py            # -> docs/img/*.png
    python scripts/make_doc_figures.py --out /tmp/img
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# Units for the axis labels, for illustration (the scenario files do not set [system] units).
DRONE_UNITS = {"z": "m", "vz": "m/s", "u": "m/s²"}
PLANAR_UNITS = {"px": "m", "py": "m", "vx": "m/s", "vy": "m/s"}


def make(out: Path, cache_dir: Path | None = None) -> list[Path]:
    """Write every figure into ``out``; returns the files written."""
    import stmpc
    from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
    from stmpc.plotting import plot_feasible_sets, plot_trajectories

    out.mkdir(parents=True, exist_ok=True)
    written = []
    drone = stmpc.load_problem("drone").with_settings(K=0.05, T_max=5)
    controller = SelfTriggeredController(drone, cache_dir=cache_dir)
    runs = [controller.run(RunOptions("uniform", seed)) for seed in (0, 1, 2)]
    fig = plot_trajectories(drone, runs, states=["z", "vz"], inputs=True, units=DRONE_UNITS,
                            title="drone: K = 0.05, T_max = 5, three runs (dots: triggers)")
    written.append(out / "drone_runs.png")
    fig.savefig(written[-1])
    for t in (3, 10, 14):
        fig = plot_feasible_sets(drone, controller.feasible_sets, t, run=runs[0],
                                 units=DRONE_UNITS)
        written.append(out / f"drone_sets_t{t}.png")
        fig.savefig(written[-1])
    planar = stmpc.load_problem("planar")
    planar_controller = SelfTriggeredController(planar, cache_dir=cache_dir)
    run = planar_controller.run(RunOptions("uniform", 0))
    fig = plot_feasible_sets(planar, planar_controller.feasible_sets, 6, dims=(0, 1), run=run,
                             units=PLANAR_UNITS)
    written.append(out / "planar_sets_t6.png")
    fig.savefig(written[-1])
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img",
                        help="output folder (default docs/img)")
    parser.add_argument("--cache-dir", type=Path, default=None,
                        help="feasible-set cache (default $STMPC_CACHE_DIR or ~/.cache/stmpc)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    for path in make(args.out, args.cache_dir):
        print(f"wrote {path}")
    print(f"wall time {time.perf_counter() - start:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
