"""The night's figure: a sky chart of the fields and the slews between them, and the
tracking error per field (lamost-mount-night --plot DIR). Headless (Agg backend)."""
from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

#: the chart's sampling of an exposure's track [s]
CHART_STEP_S = 60.0


def _track_deg(plan: Any, visit: Any) -> tuple[np.ndarray, np.ndarray]:
    """The field's sky azimuth and altitude [deg] over its exposure."""
    from ...core.sky.astrometry import altaz
    n = max(2, int(math.ceil(visit.field.exposure_s / CHART_STEP_S)) + 1)
    offsets = visit.start_s + np.linspace(0.0, visit.field.exposure_s, n)
    az, alt = altaz(plan.start_utc, offsets, visit.field.ra_deg, visit.field.dec_deg,
                    plan.site)
    return np.degrees(az), np.degrees(alt)


def _sky_chart(ax: Any, plan: Any, jobs: list[Any]) -> None:
    """Polar chart: north up, east left (as seen from below), radius the zenith distance."""
    ax.set_theta_zero_location('N')
    ax.set_theta_direction(-1)
    ax.set_rlim(0, 90)
    ax.set_yticks([30, 60, 90 - plan.alt_range_deg[0]])
    ax.set_yticklabels(['60', '30', f'{plan.alt_range_deg[0]:g}'])
    for job in jobs:
        v = job.visit
        az0, alt0 = job.start_deg
        # the slew: both axes move together, linearly enough for a chart
        s = np.linspace(0.0, 1.0, 50)
        ax.plot(np.radians(az0 + s * v.slew_deg[0]), 90 - (alt0 + s * v.slew_deg[1]),
                ls=':', color='grey', lw=0.8)
        if v.refused:
            ax.plot(np.radians(v.az_deg[0]), 90 - v.alt_deg[0], 'x', color='red')
            continue
        az, alt = _track_deg(plan, v)
        ax.plot(np.radians(az), 90 - alt, lw=2.5)
        ax.annotate(v.field.name, (math.radians(az[-1]), 90 - alt[-1]), fontsize=7)
    ax.set_title('fields (tracks during the exposures), slews (dotted); '
                 'rings: altitude [deg]', fontsize=9)


def _errors(ax: Any, rows: list[dict[str, Any]]) -> None:
    done = [r for r in rows if not r['refused']]
    x = np.arange(len(done))
    for j, (axis, colour) in enumerate((('azimuth', 'C0'), ('altitude', 'C1'))):
        rms = [r['axes'][axis]['rms_arcsec'] for r in done]
        peak = [r['axes'][axis]['max_arcsec'] for r in done]
        ax.bar(x + (j - 0.5) * 0.4, rms, 0.4, color=colour, label=f'{axis} RMS')
        ax.plot(x + (j - 0.5) * 0.4, peak, 'v', color=colour, label=f'{axis} max')
    ax.set_xticks(x)
    ax.set_xticklabels([r['field'] for r in done], fontsize=7)
    ax.set_ylabel('position error during the exposure ["]')
    ax.set_yscale('log')
    ax.legend(fontsize=7)


def night_figure(plan: Any, jobs: list[Any], rows: list[dict[str, Any]], out_dir: str) -> str:
    """Write ``night.png`` into out_dir; its path."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    os.makedirs(out_dir, exist_ok=True)
    fig = plt.figure(figsize=(12, 5.5))
    _sky_chart(fig.add_subplot(1, 2, 1, projection='polar'), plan, jobs)
    _errors(fig.add_subplot(1, 2, 2), rows)
    fig.suptitle(f'night of {plan.start_utc} UTC')
    fig.tight_layout()
    path = os.path.join(out_dir, 'night.png')
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
