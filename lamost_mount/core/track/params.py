"""The trajectory input's parameters (core/track/follower.py's rules). Declared here,
collected by core/config (docs/parameters.md is generated)."""
from __future__ import annotations

import math
from typing import Any

from ..config.param import COMMON, CONTROLLER, NONNEGATIVE, POSITIVE, Param
from ..config.param import declare as param
from ..units import arcsec_to_rad
from .follower import TrackRules

PARAMS: tuple[Param, ...] = (
    param('track_min_advance_s', CONTROLLER, 0.005, 'a trajectory point due sooner than '
          'this after the newest sample is ignored and counted (as Rubin\'s TMA ignores late '
          'track points)', 's', hi=10.0, **NONNEGATIVE, per_axis=True),
    param('track_send_ahead_s', CONTROLLER, 0.3, 'the notice a client should give: points '
          'due sooner after the newest sample are counted (recommended 0.2-0.5 s)', 's',
          hi=60.0, **NONNEGATIVE, per_axis=True),
    param('track_extrapolation_s', CONTROLLER, 1.0, 'when the trajectory runs out the '
          'reference goes on at its last velocity for at most this long, then stops the '
          'axis under control', 's', hi=60.0, **NONNEGATIVE, per_axis=True),
    param('track_jump_tolerance_arcsec', CONTROLLER, 5.0, 'a position jump of the '
          'reference where a new trajectory is spliced in, above which '
          "track_jump_policy 'refuse' refuses it", 'arcsec', hi=3.6e6, **NONNEGATIVE,
          per_axis=True),
    param('track_jump_policy', CONTROLLER, 'blend', "a jump at the splice: 'blend' fades "
          "it out over track_blend_s (within the axis' limits, else refused), 'refuse' "
          'refuses a trajectory whose jump exceeds track_jump_tolerance_arcsec (a smaller '
          'one is faded)', choices=('blend', 'refuse'), per_axis=True),
    param('track_blend_s', CONTROLLER, 0.5, 'the time a jump at the splice is faded over',
          's', hi=60.0, **POSITIVE, per_axis=True),
    param('azimuth_start_deg', COMMON, 0.0, "the azimuth axis' zero: the absolute "
          'azimuth (north through east, on the cable wrap) of its encoder angle 0, where it '
          'is at t = 0; a trajectory\'s absolute azimuths are taken relative to it (the '
          "altitude's zero is altitude_start_deg)", 'deg', lo=-540.0, hi=540.0),
    param('track_clock_window_s', CONTROLLER, 86400.0, "a trajectory whose stamp is further "
          'than this from the graph time is refused (another clock: system time against '
          'graph time)', 's', hi=1.0e9, **POSITIVE),
    param('track_partial_joints', CONTROLLER, False, 'a trajectory may name only some of '
          'the axes (the others keep theirs); false: it must name every axis'),
)
RULES: tuple[Any, ...] = ()


def axis_zero(sc: Any) -> float:
    """The absolute angle [rad] of the axis' encoder angle 0 (its position at t = 0)."""
    return math.radians(sc.altitude_start_deg if sc.axis == 'altitude' else
                        sc.azimuth_start_deg)


def track_rules(sc: Any) -> TrackRules:
    """The rules of one axis' scenario: its soft limits and drive limits, the track_*
    parameters."""
    from ..control.axis_limits import limits_from_scenario
    lim = limits_from_scenario(sc)
    return TrackRules(
        lo=math.radians(sc.soft_limit_min_deg), hi=math.radians(sc.soft_limit_max_deg),
        v_max=lim.v_max, a_max=lim.a_max, j_max=lim.j_max,
        min_advance_s=sc.track_min_advance_s, send_ahead_s=sc.track_send_ahead_s,
        extrapolation_s=sc.track_extrapolation_s,
        jump_tolerance=arcsec_to_rad(sc.track_jump_tolerance_arcsec),
        jump_policy=sc.track_jump_policy, blend_s=sc.track_blend_s)
