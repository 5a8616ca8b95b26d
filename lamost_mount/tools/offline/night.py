"""lamost-mount-night: a night of fields offline - the per-field table and a figure.

    lamost-mount-night config/nights/xinglong_winter.yaml [--plot DIR] [--json FILE]
    lamost-mount-night PLAN --fields 3 --exposure-s 30 --workers 0

Schedules the plan on the axes' derived limits (core/sky/night.py), then runs every
observed field - its slew in the operated loop, its exposure in the fast loop
(core/loop/night.py) - the fields in parallel on a local Dask cluster (``--workers``;
0: one after another in this process). Prints one row per field: the exposure's start
(UTC) and hour angle, the slew's travel, time and settle time, the tracking RMS and
maximum during the exposure per axis, the drive energy and its copper loss (both axes,
slew and exposure); a refused field prints why. ``--plot DIR`` writes the sky chart
with the slews and the error per field (night.png).
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time
from typing import Any

from ...core.config import ConfigError
from ..cli import load_scenario, write_json

#: the base scenario: both axes operated, the slew feed-forward on
DEFAULT_CONFIG = os.path.join(os.path.dirname(__file__), '..', '..', '..', 'config',
                              'operations.yaml')
AXES = ('azimuth', 'altitude')


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog='lamost-mount-night', description=__doc__.split('\n')[0])
    ap.add_argument('plan', help='the night plan (YAML: site, start_utc, fields, ...)')
    ap.add_argument('--config', help='the mount scenario (default config/operations.yaml)')
    ap.add_argument('--engine', choices=('fast', 'paths'), default='fast',
                    help="the exposures' loop: 'fast' compiled (HOSM without its slew "
                         "feed-forward), 'paths' the path objects (the scenario's controller "
                         'as it is; slow)')
    ap.add_argument('--stream', action='store_true',
                    help="the exposures follow a TCS's 20 Hz stream of the track on the "
                         "trajectory input (the stream a lockstep replay sends) instead of "
                         'the built-in track')
    ap.add_argument('--workers', type=int, default=2,
                    help='Dask worker processes (0: the fields one after another here)')
    ap.add_argument('--fields', type=int, help="only the plan's first N fields")
    ap.add_argument('--exposure-s', type=float, help="every field's exposure [s] instead of "
                    "the plan's (a short night)")
    ap.add_argument('--json', help='write the rows to this file')
    ap.add_argument('--plot', help='write night.png into this directory')
    ap.add_argument('--quiet', action='store_true')
    args = ap.parse_args(argv)
    for name, val, lo in (('--workers', args.workers, 0), ('--fields', args.fields, 1),
                          ('--exposure-s', args.exposure_s, 1e-3)):
        if val is not None and not (math.isfinite(val) and val >= lo):
            ap.error(f'{name} must be >= {lo:g}, got {val!r}')
    return args


def night_jobs(args: argparse.Namespace) -> tuple[Any, list[Any]]:
    """(plan, one job per field) from the arguments; ConfigError / ValueError on bad input."""
    from ...core.loop.night import field_jobs, night_limits
    from ...core.sky.night import load_plan, schedule
    base = load_scenario(args.config or DEFAULT_CONFIG)
    if not base.operations or set(base.axis_names) != set(AXES):
        raise ConfigError("the night's scenario must be operated ('operations: true') on "
                          "'axes: azimuth,altitude'")
    plan = load_plan(args.plan)
    fields = plan.fields[:args.fields] if args.fields else plan.fields
    if args.exposure_s:
        fields = tuple(dataclasses.replace(f, exposure_s=args.exposure_s) for f in fields)
    plan = dataclasses.replace(plan, fields=fields)
    return plan, field_jobs(base, plan, schedule(plan, night_limits(base)), args.engine,
                            args.stream)


def run_jobs(jobs: list[Any], workers: int, quiet: bool) -> list[dict[str, Any]]:
    """Every field's row, in the night's order: here, or on a local Dask cluster."""
    from ...core.loop.night import run_field
    if workers == 0:
        rows = []
        for i, job in enumerate(jobs):
            rows.append(run_field(job))
            if not quiet:
                print(f'\r  field {i + 1}/{len(jobs)}', end='', file=sys.stderr, flush=True)
        return rows
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        futures = client.map(run_field, jobs, pure=False)
        return client.gather(futures)


def _pair(row: dict[str, Any], key: str, fmt: str) -> str:
    vals = [row['axes'][a][key] for a in AXES]
    return '/'.join('-' if v is None else format(v, fmt) for v in vals)


def _energy(row: dict[str, Any], kind: str) -> float:
    return sum(row['axes'][a][f'slew_{kind}_j'] + row['axes'][a][f'exposure_{kind}_j']
               for a in AXES)


HEADER = ('field  start UTC  HA[deg]  slew az/alt [deg]  slew [s]  settle az/alt [s]  '
          'RMS az/alt ["]   max az/alt ["]   energy [kJ]  copper [kJ]')


def format_row(plan: Any, row: dict[str, Any]) -> str:
    from ...core.loop.night import utc_at
    start = utc_at(plan.start_utc, row['start_s'])[11:16]
    slew = f"{row['slew_deg'][0]:+7.1f}/{row['slew_deg'][1]:+6.1f}"
    if row['refused']:
        return f"{row['field']:5s}  refused: {row['refused']}"
    slew_s = max(row['axes'][a]['slew_time_s'] or 0.0 for a in AXES)
    return (f"{row['field']:5s}  {start}      {row['hour_angle_deg']:+6.1f}  {slew:>17s}  "
            f"{slew_s:8.1f}  {_pair(row, 'settle_s', '.3f'):>17s}  "
            f"{_pair(row, 'rms_arcsec', '.4f'):>15s}  {_pair(row, 'max_arcsec', '.4f'):>15s}  "
            f"{_energy(row, 'energy') / 1e3:11.2f}  {_energy(row, 'copper') / 1e3:11.2f}")


def summary(rows: list[dict[str, Any]]) -> str:
    """The night's totals: fields observed, slew time, worst RMS and maximum per axis."""
    done = [r for r in rows if not r['refused']]
    if not done:
        return f'0 of {len(rows)} fields observed'
    slew = sum(max(r['axes'][a]['slew_time_s'] + (r['axes'][a]['settle_s'] or 0.0)
                   for a in AXES) for r in done)
    worst = ', '.join(f"{a} RMS <= {max(r['axes'][a]['rms_arcsec'] for r in done):.4f}\" "
                      f"max <= {max(r['axes'][a]['max_arcsec'] for r in done):.4f}\""
                      for a in AXES)
    energy = sum(_energy(r, 'energy') for r in done) / 1e3
    return (f'{len(done)} of {len(rows)} fields observed; slews + settle {slew:.0f} s; '
            f'{worst}; drive energy {energy:.1f} kJ')


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        plan, jobs = night_jobs(args)
    except (ConfigError, ValueError, OSError) as exc:
        print(f'lamost-mount-night: {exc}', file=sys.stderr)
        return 2
    wall0 = time.perf_counter()
    rows = run_jobs(jobs, args.workers, args.quiet)
    if not args.quiet:
        print(file=sys.stderr)
    print(HEADER)
    for row in rows:
        print(format_row(plan, row))
    print(summary(rows))
    print(f'{sum(j.visit.end_s - j.visit.start_s for j in jobs) / 3600:.2f} h of exposure '
          f'simulated in {time.perf_counter() - wall0:.0f} s wall')
    if args.json:
        write_json(args.json, rows)
    if args.plot:
        from .night_plot import night_figure
        print(f'wrote {night_figure(plan, jobs, rows, args.plot)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
