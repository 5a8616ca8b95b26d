"""The trajectory input driven by a TCS client (examples/tcs_stream.py), against the
built-in star reference on the same star and time: per timing mode and per client
(clean 20 Hz; 10 ms of jitter and 5 % lost; the same with the client's clock 5 ms
off), the tracking RMS of both axes against the star.

    python -m lamost_mount.tools.bench.tcs [--duration 12] [--rate 500] [--mode realtime]
    python -m lamost_mount.tools.bench.tcs --table 10000     # the servo's deadlines

``--table N``: realtime, the servo's deadline statistics while it follows a stream and
while it takes one table of N points at once (decoded and checked in the controller's
worker thread).

Needs a source checkout (the client is an example, not installed). Prints one line per
run; quote its figures with the machine it names, from one run of it.
"""
import argparse
import math
import os
import subprocess
import sys

from ...core.config import Scenario
from ...core.sky.reference import on_tracks, sky_of
from ..cli import machine
from ..launch.graph import run_graph

CLIENT = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))), 'examples', 'tcs_stream.py')
STAR = dict(star_target='Capella', star_start_utc='2026-12-16T13:00:00', site='xinglong')
#: (label, the client's options)
CLIENTS = (('20 Hz', ()),
           ('20 Hz, 10 ms jitter, 5 % lost', ('--jitter', '0.01', '--drop', '0.05')),
           ('the same, the star computed 5 ms off', ('--jitter', '0.01', '--drop', '0.05',
                                                     '--clock-offset', '0.005')))


def scenarios(duration, mode, rate_hz=500.0, settle_s=2.0):
    """(the built-in star run, the trajectory run): both axes, on the star at t = 0."""
    from ...core.sky.astrometry import altaz
    from ...core.sky.catalogue import SITES, parse_target
    star = Scenario(reference='star', axes='azimuth,altitude', duration_s=duration,
                    settle_s=settle_s, mode=mode, rate_hz=rate_hz, **STAR)
    _, ra, dec = parse_target(STAR['star_target'])
    az, alt = altaz(STAR['star_start_utc'], [0.0], ra, dec, SITES[STAR['site']])
    stream = star.replace(reference='trajectory', azimuth_start_deg=math.degrees(az[0]),
                          altitude_start_deg=math.degrees(alt[0]))
    return star, stream


def targets(star):
    """The star's track per axis, in the axes' encoder angles."""
    return on_tracks(star, sky_of(star))[1]


def beside_client(argv, sc, domain, timeout_s=60.0, **run):
    """The graph of ``sc`` on ``domain`` with a client process ``argv`` beside it (it
    waits for the graph on its own): (the launcher's metrics, the client's output, its
    stderr, its exit code); a client still running ``timeout_s`` after the graph is
    killed. ``run``: run_graph's further arguments."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    client = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True)
    try:
        m = run_graph(sc, domain_id=domain, progress=False, **run)
    finally:
        try:
            out, err = client.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            client.kill()
            out, err = client.communicate()
    return m, out, err, client.returncode


def streamed(stream, star, domain, *options):
    """The trajectory run with the client: (metrics, its output, its stderr, its exit)."""
    if not os.path.exists(CLIENT):
        raise SystemExit(f'{CLIENT}: the TCS client example (a source checkout) is needed')
    argv = [sys.executable, CLIENT, '--duration', str(stream.duration_s), *options]
    return beside_client(argv, stream, domain, 120.0, targets=targets(star))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--duration', type=float, default=12.0)
    ap.add_argument('--rate', type=float, default=500.0)
    ap.add_argument('--mode', action='append', choices=('lockstep', 'realtime'))
    ap.add_argument('--domain-id', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', 0)))
    ap.add_argument('--table', type=int, default=0, metavar='N')
    args = ap.parse_args(argv)
    if args.table:
        return deadlines(args)
    print(f'# {machine()}; Capella from Xinglong, both axes, {args.rate:g} Hz, '
          f'{args.duration:g} s, RMS after 2 s against the star ["]')
    domains = iter(range(args.domain_id, args.domain_id + 100))   # a graph each: no
    for mode in args.mode or ('lockstep', 'realtime'):            # latched leftovers
        star, stream = scenarios(args.duration, mode, args.rate)
        m = run_graph(star, domain_id=next(domains), progress=False)
        print(f"{mode:8s} built-in star: azimuth "
              f"{m['axes']['azimuth']['position_error_rms_arcsec']:.5f}, altitude "
              f"{m['axes']['altitude']['position_error_rms_arcsec']:.5f}", flush=True)
        for label, options in CLIENTS:
            m, out, _, code = streamed(stream, star, next(domains), *options)
            if 'failure' in m or code:
                print(f'{mode:8s} {label}: failed ({m.get("failure")}, client {code})')
                continue
            print(f"{mode:8s} {label}: azimuth "
                  f"{m['axes']['azimuth']['target_error_rms_arcsec']:.5f}, altitude "
                  f"{m['axes']['altitude']['target_error_rms_arcsec']:.5f}; "
                  f"{out.strip()}", flush=True)
    return 0


def deadlines(args):
    """Realtime: the plant's late commands and lateness, the loop's latency, with a
    stream and with one table of args.table points."""
    star, stream = scenarios(args.duration, 'realtime', args.rate)
    print(f'# {machine()}; realtime {args.rate:g} Hz, both axes, {args.duration:g} s')
    for i, (label, options) in enumerate((('stream 20 Hz', ()), (
            f'one table of {args.table} points', ('--table', str(args.table))))):
        m, out, _, code = streamed(stream, star, args.domain_id + i, *options)
        if 'failure' in m or code:
            print(f'{label}: failed ({m.get("failure")}, client {code})')
            continue
        tr = m['trajectory']
        print(f"{label}: late commands {m['late_commands']} of {m['commands_received']}, "
              f"late ticks {m['late_ticks']}, max lateness {m['max_lateness_us']:.0f} us, "
              f"loop latency p99 {m['loop_latency_p99_us']:.0f} us; trajectories "
              f"{tr.get('trajectories')} (refused {tr.get('trajectories_refused')}); RMS "
              f"azimuth {m['axes']['azimuth']['target_error_rms_arcsec']:.5f}\"", flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
