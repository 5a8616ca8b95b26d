"""A short night in the node graph, driven by the TCS client (examples/tcs_night.py):
per field the slew, the settle and the tracking until the next slew, in lockstep and in
real time.

    python -m lamost_mount.tools.bench.night_graph [--plan config/nights/short.yaml]
        [--modes lockstep,realtime] [--rate 1000]

The graph is config/operations.yaml's operated mount with ``reference: trajectory``, no
script and control free, delay compensation in real time; graph time 0 is the plan's
start and the axes' zeros its park position (what ``tcs_night.py --print-launch``
gives). The client takes control, enables, and per field slews, streams at 20 Hz, waits
for in position, exposes and goes on; then stops and disables. Figures from the
launcher's report (on the truth): per field and axis the slew time, the settle time, the
RMS and maximum error from in position to the next slew.
"""
from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from ...core.sky.night import load_plan
from ..cli import load_scenario, machine
from .tcs import beside_client

ROOT = os.path.join(os.path.dirname(__file__), '..', '..', '..')
CLIENT = os.path.join(ROOT, 'examples', 'tcs_night.py')
BASE = os.path.join(ROOT, 'config', 'operations.yaml')
PLAN = os.path.join(ROOT, 'config', 'nights', 'short.yaml')
#: graph time beyond the client's estimate of the night [s] (connection, stop, disable)
SPARE_S = 10.0


def night_scenario(plan_path: str, mode: str, rate_hz: float = 1000.0) -> Any:
    """The operated graph's scenario for the plan (module doc)."""
    plan = load_plan(plan_path)
    estimate = sum(f.exposure_s + 6.0 for f in plan.fields)
    return load_scenario(BASE, reference='trajectory', operations_script='',
                         operations_holder='', star_start_utc=plan.start_utc,
                         azimuth_start_deg=plan.park_deg[0],
                         altitude_start_deg=plan.park_deg[1], mode=mode, rate_hz=rate_hz,
                         delay_compensation=mode == 'realtime',
                         duration_s=estimate + SPARE_S)


def run_night(plan_path: str, mode: str, domain: int, rate_hz: float = 1000.0,
              *options: str) -> tuple[dict[str, Any], str, str, int]:
    """The short night in the graph: (the launcher's metrics, the client's output, its
    stderr, its exit code)."""
    if not os.path.exists(CLIENT):
        raise SystemExit(f'{CLIENT}: the TCS client example (a source checkout) is needed')
    return beside_client([sys.executable, CLIENT, plan_path, *options],
                         night_scenario(plan_path, mode, rate_hz), domain)


def field_rows(m: dict[str, Any]) -> list[str]:
    """The per-field lines of a run's report (one per slew, both axes)."""
    ops = m.get('operations', {})
    slews = {axis: rep['slews'] for axis, rep in ops.items()}
    rows = []
    for i in range(min((len(s) for s in slews.values()), default=0)):
        cells = []
        for axis in ('azimuth', 'altitude'):
            f = slews[axis][i]
            settle = '-' if f['settle_s'] is None else f"{f['settle_s']:.3f}"
            rms, peak = f.get('track_rms_arcsec'), f.get('track_max_arcsec')
            cells.append(f"{axis} slew {f['slew_time_s']:.2f} s settle {settle} s track RMS "
                         f"{'-' if rms is None else format(rms, '.4f')}\" max "
                         f"{'-' if peak is None else format(peak, '.4f')}\"")
        rows.append(f'  field {i + 1}: ' + '; '.join(cells))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--plan', default=PLAN)
    ap.add_argument('--modes', default='lockstep,realtime')
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--domain', type=int, default=57)
    args = ap.parse_args(argv)
    print(f'# {machine()}; {os.path.basename(args.plan)}, {args.rate:g} Hz, both axes')
    for i, mode in enumerate(args.modes.split(',')):
        m, out, err, code = run_night(args.plan, mode, args.domain + i, args.rate)
        print(f'{mode}: client exit {code}, {out.strip().splitlines()[-1] if out else err}')
        if 'failure' in m:
            print(f"  failure: {m['failure']}")
        for line in field_rows(m):
            print(line)
        tr = m.get('trajectory', {})
        print(f"  trajectories {tr.get('trajectories')}, refused "
              f"{tr.get('trajectories_refused')} ({tr.get('last_trajectory_refusal')})")
    return 0


if __name__ == '__main__':
    sys.exit(main())
