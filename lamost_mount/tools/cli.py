"""Command-line pieces shared by the tools: the scenario options, parameter files,
and the 'both' loop over the paper's two references.

A scenario comes from a ROS 2 parameter file (``--config``, default
config/default.yaml) plus overrides (``--set KEY=VALUE``, ``--reference``,
``--duration`` ...); every value is checked by the schema (core/config.py).
"""
import argparse
import os
import sys

from ..core.config import ConfigError, Scenario, parse_param_file

REFERENCES = ('sine', 'slope', 'tracking', 'star', 'both')


def add_scenario_options(ap):
    """The options every tool that runs a scenario takes."""
    ap.add_argument('--config', help='ROS 2 parameter file (default: config/default.yaml)')
    ap.add_argument('--reference', choices=REFERENCES,
                    help="'both': the paper's two references, one after the other")
    ap.add_argument('--target', help="reference 'star': a catalogue name, 'RA,DEC' [deg] "
                    "or 'zenith_pass' (parameter star_target)")
    ap.add_argument('--start', help="reference 'star': UTC start, ISO 8601 (star_start_utc)")
    ap.add_argument('--axis', choices=('azimuth', 'altitude'),
                    help='the mount axis the loop drives (parameter axis)')
    ap.add_argument('--axes', choices=('azimuth', 'altitude', 'azimuth,altitude'),
                    help="the axes driven, each its own loop: 'azimuth,altitude' both "
                    '(parameter axes)')
    ap.add_argument('--duration', type=float, help='simulated seconds')
    ap.add_argument('--settle', type=float, help='score from this time on [s]')
    ap.add_argument('--rate', type=float, help='sample rate [Hz]')
    ap.add_argument('--seed', type=int)
    ap.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                    help='override any parameter (YAML value syntax), repeatable')
    ap.add_argument('--json', metavar='PATH', help='write the metrics as JSON')
    ap.add_argument('--plot', metavar='DIR', help="write the paper's figures (PNG) to DIR")
    ap.add_argument('--quiet', action='store_true', help='no progress output')
    return ap


def scenario_parser(prog, description):
    return add_scenario_options(argparse.ArgumentParser(prog=prog, description=description))


def scenario_from_args(args):
    """Scenario from --config plus the command-line overrides."""
    import yaml
    over = {}
    for item in args.set:
        if '=' not in item:
            raise ConfigError(f'--set expects KEY=VALUE, got {item!r}')
        key, val = item.split('=', 1)
        over[key.strip()] = yaml.safe_load(val)
    for key, val in (('reference', args.reference if args.reference != 'both' else None),
                     ('duration_s', args.duration), ('rate_hz', args.rate),
                     ('seed', args.seed), ('settle_s', args.settle),
                     ('star_target', args.target), ('star_start_utc', args.start),
                     ('axis', args.axis), ('axes', args.axes)):
        if val is not None:
            over[key] = val
    return load_scenario(args.config or default_config_path(), **over)


def references(args, sc):
    """The references a run covers: both of the paper's, or the scenario's."""
    return ['sine', 'slope'] if args.reference == 'both' else [sc.reference]


def star_run(sc, ref):
    """(scenario, reference objects) of a run of reference ``ref``: for 'star' the
    track of each of the scenario's axes (a list, in order), described on stdout,
    and for the altitude axis the plant's start altitude set from it; else
    (sc, None)."""
    if ref != 'star':
        return sc, None
    from ..core.sky.reference import describe, on_tracks, sky_of
    sky = sky_of(sc)
    print(describe(sky, sc))
    return on_tracks(sc, sky)


def load_scenario(path=None, **overrides):
    """Load and validate a ROS 2 parameter file; ``None`` gives the defaults."""
    import yaml
    values = {}
    if path is not None:
        try:
            with open(path, 'r', encoding='utf-8') as fh:
                data = yaml.safe_load(fh)
        except yaml.YAMLError as exc:
            raise ConfigError(f'{path}: not valid YAML: {exc}') from None
        values = parse_param_file(data if data is not None else {})
    try:
        return Scenario(values, **overrides)
    except ConfigError as exc:
        where = f'{path}: ' if path else ''
        raise ConfigError(f'{where}{exc}') from None


def default_config_path():
    """Path of the default scenario file (installed share/ or the source tree)."""
    return config_path('default.yaml')


def config_path(name):
    """Path of a file of config/ (the source tree, the ament share/ or the
    environment's share/), or None."""
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.path.join(os.path.dirname(os.path.dirname(here)), 'config', name)]
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.append(os.path.join(get_package_share_directory('lamost_mount'),
                                       'config', name))
    except Exception:  # noqa: BLE001 - not installed in an ament prefix
        pass
    candidates.append(os.path.join(sys.prefix, 'share', 'lamost_mount', 'config', name))
    for cand in candidates:
        if os.path.isfile(cand):
            return cand
    return None


def write_json(path, results):
    """The metrics of one run (a dict) or of several (a list) as JSON."""
    import json
    with open(path, 'w', encoding='utf-8') as fh:
        json.dump(results[0] if len(results) == 1 else results, fh, indent=2,
                  sort_keys=True, default=str)
        fh.write('\n')


def machine():
    """The machine every absolute figure is measured on: CPU model, clock, cores."""
    import platform
    model, mhz = platform.machine(), None
    try:
        with open('/proc/cpuinfo', encoding='ascii', errors='replace') as fh:
            for line in fh:
                key, _, val = line.partition(':')
                if key.strip() == 'model name':
                    model = val.strip()
                elif key.strip() == 'cpu MHz' and mhz is None:
                    mhz = float(val)
    except OSError:
        pass
    clock = f' at {mhz / 1000:.1f} GHz' if mhz else ''
    return (f'{model}{clock}, {os.cpu_count()} cores, Python {platform.python_version()}')


#: Fast DDS reads its default profiles from this file (config/fastdds_profile.xml:
#: quicker participant discovery for processes that start at once)
DDS_PROFILE_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'


def dds_environment(env):
    """``env`` for the graph's processes: localhost discovery and the package's Fast DDS
    profile, unless the caller's environment sets them already."""
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    profile = config_path('fastdds_profile.xml')
    if profile is not None:
        env.setdefault(DDS_PROFILE_ENV, profile)
    return env
