"""The README's parameter and topic tables, generated from the schema.

``python -m lamost_mount.readme_tables README.md`` rewrites the blocks between
``<!-- params:begin -->`` / ``<!-- params:end -->`` and ``<!-- topics:begin -->`` /
``<!-- topics:end -->``; test/test_readme.py fails when the README is stale.
"""
import re
import sys

from .scenario import PARAMS

TOPIC_ROWS = (
    # key, publisher -> subscribers, content and units
    ('encoder', 'plant → observer, controller (its observer watch and degraded law)',
     "name ['azimuth'], position θ_m [rad], velocity θ'_m [rad/s]; noisy encoder"),
    ('applied_voltage', 'plant → observer, recorder',
     'vector.x: voltage [V] the drive applied over [t_k, t_k+1) (after clamping)'),
    ('drive_voltage', 'controller → plant',
     'vector.x: commanded voltage [V]; stamp = the sample time it acts from'),
    ('observer_state', 'observer → controller, recorder',
     "one point for 'azimuth': positions θ̂ [rad], velocities θ̂' [rad/s], accelerations "
     "θ̂'' [rad/s²], effort d̂ disturbance at the motor shaft [N·m], time_from_start: age "
     "of the estimate (time since the observer started or restarted it) [s]"),
    ('observer_acceleration', 'observer → (tools)', "accel.angular.z: θ̂'' [rad/s²]"),
    ('observer_disturbance', 'observer → (tools)',
     'wrench.torque.z: d̂, total disturbance at the motor shaft [N·m]'),
    ('reference', 'controller → recorder',
     "positions k(t) [rad], velocities k'(t) [rad/s], accelerations k''(t) [rad/s²]"),
    ('truth', 'plant → recorder (evaluation only)',
     "true θ [rad], θ' [rad/s], θ'' [rad/s²], effort d = (friction + wind)/N + cogging "
     "[N·m, motor shaft]"),
    ('clock', 'plant → all (use_sim_time)', 'simulated time t_k = k / rate_hz'),
    ('diagnostics', 'every node', 'rates, counts of refused/late/missed inputs, errors'),
)


def params_table():
    rows = ['| parameter | node | default | unit | allowed | meaning |',
            '|---|---|---|---|---|---|']
    for p in PARAMS:
        default = repr(p.default) if not isinstance(p.default, bool) else str(p.default).lower()
        rows.append(f'| `{p.name}` | {p.section} | {default} | {p.unit} | '
                    f'{p.range_text()} | {p.description.replace("|", "/")} |')
    return '\n'.join(rows)


def topics_table():
    from .nodes.common import TOPIC_TYPES, TOPICS
    rows = ['| topic | type | from → to | content (SI units) |', '|---|---|---|---|']
    for key, flow, content in TOPIC_ROWS:
        rows.append(f'| `{TOPICS[key]}` | `{TOPIC_TYPES[key]}` | {flow} | {content} |')
    return '\n'.join(rows)


def render(text):
    for tag, table in (('params', params_table()), ('topics', topics_table())):
        text = re.sub(rf'(<!-- {tag}:begin -->\n)(?:.*?\n)?(<!-- {tag}:end -->)',
                      lambda m: m.group(1) + table + '\n' + m.group(2), text, flags=re.S)
    return text


if __name__ == '__main__':
    path = sys.argv[1]
    with open(path, encoding='utf-8') as fh:
        old = fh.read()
    with open(path, 'w', encoding='utf-8') as fh:
        fh.write(render(old))
