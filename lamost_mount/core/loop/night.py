"""A night of fields offline: each field's slew in the operated loop, its exposure in the
fast loop (docs/night.md).

core/sky/night.py schedules the plan (when each field's exposure starts, where the
axes are, which fields are refused). Each observed field is then two runs:

1. **the slew** (:func:`slew_scenario`): an operated run of both axes through the path
   objects (operated.py). The axes start at rest on their brakes at the previous
   field's scheduled end (the park position for the first), are enabled at
   ``ENABLE_AT_S`` and slewed at ``SLEW_AT_S`` onto the field's track (``slew star``:
   the star's track, computed for the slew's scheduled start); the run goes on until
   the RMS window after in position is covered. Figures per axis: slew time, settle time
   (end of the profile to in position, on the truth), peak error during the slew, RMS
   over the 15 s after in position, drive energy.
2. **the exposure** (:func:`exposure_scenario`): the field's track from the exposure's
   scheduled start, per axis in the fast loop (or the path objects: ``engine``), starting
   ``LEAD_S`` before the shutter opens on the track at rest (the scenario's usual start;
   those seconds are not scored). Figures per axis over the exposure: tracking RMS and
   maximum, drive energy.

Drive energy [J]: the motor's electrical input, the integral of u * i (:func:`energy`),
and its copper loss, the integral of R i^2. Each run's state is its own: the exposure does not start
from the slew's end state (the operated run's RMS after in position shows that
transition). Fields are independent given the schedule, so they run in parallel.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..sky.night import NightPlan, Visit

#: the slew run's script: enable, then the slew onto the field [s of the run]
ENABLE_AT_S = 0.2
SLEW_AT_S = 1.0
#: the slew run goes on this long after the schedule's slew time: settle, in position,
#: its hold and the 15 s RMS window
SLEW_TAIL_S = 20.0
#: the exposure run starts this long before the shutter opens (not scored)
LEAD_S = 5.0
#: the TCS's stream of an exposure's track (core/track/stream.py): points per second,
#: send-ahead [s]
STREAM_RATE_HZ, STREAM_AHEAD_S = 20.0, 0.3
#: the travel layers beyond the soft limits the night sets per field [deg]
SWITCH_MARGIN_DEG, HARD_MARGIN_DEG = 0.5, 1.0
#: the soft limits' parameter range [deg] (operations/params.py)
SOFT_RANGE_DEG = 400.0


@dataclass(frozen=True)
class FieldJob:
    """What one field's runs need: the base scenario (operated, both axes), the plan,
    the visit and where the axes start its slew (az, alt [deg], the wrapped azimuth)."""
    base: Any
    plan: NightPlan
    visit: Visit
    start_deg: tuple[float, float]
    engine: str = 'fast'
    stream: bool = False     #: the exposure follows a TCS's stream of the track


def utc_at(start_utc: str, offset_s: float) -> str:
    """The ISO UTC time ``offset_s`` after ``start_utc`` (millisecond precision)."""
    from datetime import datetime, timedelta
    t = datetime.fromisoformat(start_utc) + timedelta(seconds=offset_s)
    return t.isoformat(timespec='milliseconds')


def starts(plan: NightPlan, visits: list[Visit]) -> list[tuple[float, float]]:
    """Where the axes are when each visit's slew begins (az, alt [deg]): the previous
    observed field's end, the park position before the first."""
    now, out = plan.park_deg, []
    for v in visits:
        out.append(now)
        if not v.refused:
            now = (v.az_deg[1], v.alt_deg[1])
    return out


def _travel_limits(lo: float, hi: float, start: float, prefix: str) -> dict[str, float]:
    """Soft limits, limit switches and hard limits [deg] of one axis in its encoder angle
    (theta = angle - start) from its absolute range (within the soft limits' range)."""
    a, b = max(lo - start, -SOFT_RANGE_DEG), min(hi - start, SOFT_RANGE_DEG)
    return {f'{prefix}soft_limit_min_deg': a, f'{prefix}soft_limit_max_deg': b,
            f'{prefix}limit_switch_min_deg': a - SWITCH_MARGIN_DEG,
            f'{prefix}limit_switch_max_deg': b + SWITCH_MARGIN_DEG,
            f'{prefix}hard_limit_min_deg': a - HARD_MARGIN_DEG,
            f'{prefix}hard_limit_max_deg': b + HARD_MARGIN_DEG}


def slew_scenario(job: FieldJob) -> Any:
    """The operated scenario of the field's slew (module doc): the star at the slew run's
    t = 0 is placed on the cable wrap as the schedule placed it, the axes start at
    ``job.start_deg``."""
    from ..operations.targets import operated_scenario
    from ..sky.reference import sky_of
    v, plan = job.visit, job.plan
    t0 = v.start_s - v.slew_s - SLEW_AT_S          # the run's t = 0, from the night's start
    star = {'star_target': f'{v.field.ra_deg},{v.field.dec_deg}',
            'star_start_utc': utc_at(plan.start_utc, t0)}
    duration = SLEW_AT_S + v.slew_s + SLEW_TAIL_S
    sc = job.base.replace(**star, duration_s=duration, settle_s=0.0)
    sky = sky_of(sc)
    # the azimuth turn: the schedule's wrapped azimuth at the exposure's start
    k_exp = sky.azimuth.derivatives(v.start_s - t0)[0]
    az0 = math.degrees(sky.azimuth.origin)
    az0 += 360.0 * round((v.az_deg[0] - az0 - math.degrees(k_exp)) / 360.0)
    az_start, alt_start = job.start_deg
    values = {
        'operations_script': f'{ENABLE_AT_S:g} enable; {SLEW_AT_S:g} slew star',
        'azimuth.operations_star_offset_deg': az0 - az_start,
        'altitude.operations_star_offset_deg': math.degrees(sky.altitude.origin) - alt_start,
        **_travel_limits(*plan.az_wrap_deg, az_start, 'azimuth.'),
        **_travel_limits(*plan.alt_range_deg, alt_start, 'altitude.'),
        # the encoder's plausibility check: any angle inside the travel
        'encoder_position_limit_arcsec': (SOFT_RANGE_DEG + 2 * HARD_MARGIN_DEG) * 3600.0,
    }
    return operated_scenario(sc.replace(**values))


def exposure_scenario(job: FieldJob) -> Any:
    """The scenario of the field's exposure (module doc): not operated, the star from
    LEAD_S before the shutter opens, scored after LEAD_S."""
    v = job.visit
    return job.base.replace(
        operations=False, operations_script='', hosm_feedforward=job.engine == 'paths'
        and job.base.hosm_feedforward, reference='star',
        star_target=f'{v.field.ra_deg},{v.field.dec_deg}',
        star_start_utc=utc_at(job.plan.start_utc, v.start_s - LEAD_S),
        duration_s=LEAD_S + v.field.exposure_s, settle_s=LEAD_S)


def energy(sc_axis: Any, tr: dict[str, Any], lo: int = 0) -> tuple[float, float]:
    """(the drive's electrical input, its copper loss) over samples lo.. [J] (module doc):
    the armature's power balance u i = R i^2 + Ke N omega i + L i di/dt summed over the
    samples (i = T / Kt, T the motor torque, N omega the motor's speed; Ke = Kt in SI
    units) - the sampled voltage would miss where in the sample the chattering current
    is."""
    i = tr['torque'][lo:] / sc_axis.Kt
    copper = float(np.sum(sc_axis.R * i * i) * sc_axis.ts)
    shaft = float(np.sum(tr['torque'][lo:] * sc_axis.gear_ratio * tr['omega'][lo:]) * sc_axis.ts)
    field = 0.5 * sc_axis.L * float(i[-1] ** 2 - i[0] ** 2) if i.size else 0.0
    return copper + shaft + field, copper


def run_slew(job: FieldJob) -> dict[str, dict[str, Any]]:
    """The slew's figures per axis (module doc)."""
    from .operated import simulate_operated
    sc = slew_scenario(job)
    metrics, traces, loop = simulate_operated(sc)
    out = {}
    for m, tr, sc_axis in zip(metrics, traces, sc.axis_scenarios()):
        fig = m['slews'][0] if m['slews'] else {}
        e_in, e_cu = energy(sc_axis, tr)
        out[m['axis']] = {
            'slew_time_s': fig.get('slew_time_s'), 'settle_s': fig.get('settle_s'),
            'peak_error_slew_arcsec': fig.get('peak_error_slew_arcsec'),
            'rms_after_in_position_arcsec': fig.get('rms_after_in_position_arcsec'),
            'slew_energy_j': e_in, 'slew_copper_j': e_cu, 'final_state': m['final_state']}
    return out


def exposure_run(job: FieldJob) -> tuple[Any, list[Any], list[Any]]:
    """The exposure's scenario and each axis' reference: the field's track, or with
    ``job.stream`` a trajectory input (``reference: trajectory``, the axes' zeros where
    the track starts) fed the TCS's 20 Hz stream of it; and the stream's messages (what a
    client replaying it sends: core/track/stream.py)."""
    from ..control.reference import make_reference
    from ..sky.reference import on_tracks, sky_of
    from ..track.params import axis_zero
    from ..track.stream import feed, stream_messages
    sc = exposure_scenario(job)
    sky = sky_of(sc)
    sc, tracks = on_tracks(sc, sky)
    if not job.stream:
        return sc, tracks, []
    sc = sc.replace(reference='trajectory',
                    azimuth_start_deg=math.degrees(sky.azimuth.origin))
    scs = sc.axis_scenarios()
    zeros = [axis_zero(s) for s in scs]
    messages = stream_messages(tracks, zeros, sc.axis_names, sc.duration_s,
                               STREAM_RATE_HZ, STREAM_AHEAD_S)
    followers = [make_reference(s) for s in scs]
    if feed(followers, messages, sc.axis_names, zeros):     # type: ignore[arg-type]
        raise ValueError(f'{job.visit.field.name}: the stream of its track was refused')
    return sc, followers, messages


def run_exposure(job: FieldJob) -> dict[str, dict[str, Any]]:
    """The exposure's figures per axis (module doc)."""
    from .servo import simulate
    sc, refs, _ = exposure_run(job)
    out = {}
    for sc_axis, ref in zip(sc.axis_scenarios(), refs):
        m, tr = simulate(sc_axis, reference_obj=ref, engine=job.engine)
        e_in, e_cu = energy(sc_axis, tr, int(round(LEAD_S * sc_axis.rate_hz)))
        out[sc_axis.axis] = {
            'rms_arcsec': m['position_error_rms_arcsec'],
            'max_arcsec': m['position_error_max_arcsec'],
            'exposure_energy_j': e_in, 'exposure_copper_j': e_cu, 'engine': m['engine']}
    return out


def run_field(job: FieldJob) -> dict[str, Any]:
    """One field's row: the visit's schedule, the slew's and the exposure's figures per
    axis (a refused field: its reason only)."""
    v = job.visit
    row: dict[str, Any] = {
        'field': v.field.name, 'ra_deg': v.field.ra_deg, 'dec_deg': v.field.dec_deg,
        'exposure_s': v.field.exposure_s, 'start_s': v.start_s, 'hour_angle_deg':
        v.hour_angle_deg, 'az_deg': v.az_deg, 'alt_deg': v.alt_deg, 'slew_deg': v.slew_deg,
        'refused': v.refused, 'axes': {}}
    if v.refused:
        return row
    slew, exposure = run_slew(job), run_exposure(job)
    row['axes'] = {axis: {**slew[axis], **exposure[axis]} for axis in slew}
    return row


def field_jobs(base: Any, plan: NightPlan, visits: list[Visit], engine: str = 'fast',
               stream: bool = False) -> list[FieldJob]:
    """One job per visit, in the night's order."""
    return [FieldJob(base, plan, v, s, engine, stream)
            for v, s in zip(visits, starts(plan, visits))]


def night_limits(base: Any) -> dict[str, tuple[float, float]]:
    """Per axis the velocity [rad/s] and acceleration [rad/s^2] limits the slews are
    planned within (core/control/axis_limits.py), as core/sky/night.schedule takes them."""
    from ..control.axis_limits import limits_from_scenario
    out = {}
    for axis in ('azimuth', 'altitude'):
        lim = limits_from_scenario(base.for_axis(axis))
        out[axis] = (lim.v_max, lim.a_max)
    return out
