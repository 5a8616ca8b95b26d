"""Offline closed-loop simulator: plant + encoder + observer + HOSM in one process.

The paper's setting: observer and controller sampled at ``rate_hz`` with a
zero-order hold on the voltage and no computation delay. Each sample k:

    1. truth_k = plant state at t_k          (for scoring only)
    2. y_k     = encoder(theta_k, omega_k)
    3. est_k   = observer.correct(y_k)
    4. u_k     = controller(k(t_k), est_k)   (s = theta_hat - k, s', s'' from est_k)
    5. plant.step(u_k, Ts); observer.predict(u_k)

With command_delay_steps = D the command of step 4 is applied D samples later
(D = 1 is what the realtime ROS graph has); delay_compensation then makes
step 4 aim at the observer's one-step prediction and k(t_k+1).

The ROS nodes call the same classes in the same order (lamost_mount/nodes).

Usage: ``lamost-mount-sim --reference sine --duration 20 --json out.json``
(also ``python -m lamost_mount.sim``).
"""
import argparse
from collections import deque
import json
import sys
import time

import numpy as np

from .encoder import Encoder
from .link import LossyLink, delay_steps
from .metrics import compute_metrics
from .observer import AdaptiveObserver
from .plant import MountPlant
from .reference import make_reference
from .scenario import ConfigError, default_config_path, load_scenario
from .units import arcsec_to_rad
from .wind import make_rng


class ServoLoop:
    """The sampled control loop of one scenario (all components, SI units)."""

    def __init__(self, sc, reference=None, controller=None, reference_obj=None):
        from .baselines import LevantDifferentiator, make_controller
        from .supervisor import DegradedLaw, ObserverWatch
        self.sc = sc
        self.ts = sc.ts
        self.plant = MountPlant.from_scenario(sc)
        self.encoder = Encoder(sc.position_noise, sc.velocity_noise,
                               make_rng(sc.seed, 'encoder'),
                               arcsec_to_rad(sc.encoder_resolution_arcsec))
        self.observer = AdaptiveObserver.from_scenario(sc)
        self.controller = controller if controller is not None else make_controller(sc)
        if hasattr(self.controller, 'reset'):
            self.controller.reset()
        self.differentiator = (LevantDifferentiator.from_scenario(sc)
                               if sc.controller == 'hosm_levant' else None)
        self.reference = (reference_obj if reference_obj is not None
                          else make_reference(sc, reference))
        self.k = 0
        # command path: command_delay_steps + extra delay, losses (link.py); the
        # drive holds the newest command that arrived
        self.command_link = LossyLink.from_scenario(sc, 'command')
        self.u_hold = 0.0
        # encoder path to the observer (the controller's own encoder input is direct)
        self.encoder_link = LossyLink.from_scenario(sc, 'encoder')
        self.d_enc = delay_steps(sc.encoder_extra_delay_s, sc.rate_hz)
        self.u_hist = deque([0.0] * self.d_enc)      # voltages over [t_k-d, t_k)
        self.obs_k0 = 0                              # first sample of the (restarted) observer
        # observer outage (offline fault) and the controller's degraded law
        n0 = int(round(sc.observer_outage_start_s * sc.rate_hz))
        self.outage = (n0, n0 + int(round(sc.observer_outage_s * sc.rate_hz)))
        self.watch = ObserverWatch(sc.observer_timeout_periods,
                                   sc.observer_recovery_periods, lockstep=False)
        self.degraded = DegradedLaw(sc.degraded_law, sc)
        # mean of the nominal commands (10 ms): the equivalent control of the
        # switching law, from which the degraded PID takes over bumpless
        self.u_avg = 0.0
        self.avg_gain = DegradedLaw.average_gain(sc.ts)

    def _next_voltage(self):
        line = self.command_link.line
        if not line:
            return self.plant.u
        return self.plant.limit(line[0] if line[0] is not None else self.u_hold, self.ts)

    def _estimate(self, k, y):
        """Observer output for sample k, or None during an outage."""
        n0, n1 = self.outage
        if n0 <= k < n1:
            if k == n1 - 1:                    # restarted fresh after the outage
                self.observer = AdaptiveObserver.from_scenario(self.sc)
                self.encoder_link = LossyLink.from_scenario(self.sc, 'encoder')
                self.obs_k0 = n1
            return None
        if not self.encoder_link.active:
            return self.observer.correct(*y)
        y_obs = self.encoder_link.transmit(y)
        if k - self.obs_k0 < self.d_enc:       # nothing has come through the link yet
            return self.observer.coast()
        est = self.observer.correct(*y_obs) if y_obs is not None else self.observer.coast()
        return est if self.d_enc == 0 else self.observer.forecast(self.u_hist)

    def step(self):
        """One sample; returns (truth, measurement, estimate, ref, applied u)."""
        t = self.k * self.ts
        truth = self.plant.truth()
        y = self.encoder.measure(truth.theta, truth.omega)
        ref = self.reference.derivatives(t)
        if self.sc.controller != 'hosm_levant':     # the laws that need the observer
            self.watch.note_encoder(self.k)
        self.degraded.observe(ref, y[0], y[1])
        est = self._estimate(self.k, y)
        if est is not None and self.watch.note_state(self.k):
            self.degraded.release()
        degraded = self.watch.degraded
        if degraded:
            ref_cmd = (self.reference.derivatives(t + self.ts) if self.sc.delay_compensation
                       else ref)
            u_cmd = self.degraded.compute(ref_cmd, y[0], y[1], self.u_avg)
        elif est is None:
            u_cmd = None                     # stale, not yet timed out: no command sent
        else:
            u_cmd = self._nominal(t, truth, y, est, ref)
            self.u_avg += self.avg_gain * (u_cmd - self.u_avg)
        if est is None:
            est = self.observer.coast()
        # nothing sent: the drive holds what it has
        v = self.command_link.idle() if u_cmd is None else self.command_link.transmit(u_cmd)
        if v is not None:
            self.u_hold = v
        u = self.plant.step(self.u_hold, self.ts)
        n0, n1 = self.outage
        if not n0 <= self.k < n1:
            self.observer.predict(self.u_hist[0] if self.d_enc else u)
        if self.d_enc:
            self.u_hist.append(u)
            self.u_hist.popleft()
        self.k += 1
        return truth, y, est, ref, u

    def _nominal(self, t, truth, y, est, ref):
        ctl_est, ctl_ref = est, ref
        if self.sc.delay_compensation:
            # the command acts from t_k+1: aim at the state and reference there
            ctl_est = self.observer.lookahead(self._next_voltage())
            ctl_ref = self.reference.derivatives(t + self.ts)
        pos, vel, acc = ctl_est.position, ctl_est.velocity, ctl_est.acceleration
        if self.sc.position_source == 'measured':
            pos = y[0] + (ctl_est.position - est.position)
        if self.sc.controller == 'hosm_true_accel':
            acc = truth.accel                  # the observer's upper bound
        elif self.differentiator is not None:  # Levant: s, s', s'' from the encoder alone
            z0, z1, z2 = self.differentiator.update(y[0] - ctl_ref[0])
            pos, vel, acc = ctl_ref[0] + z0, ctl_ref[1] + z1, ctl_ref[2] + z2
        return self.controller.compute(ctl_ref, pos, vel, acc)


TRACE_FIELDS = ('t', 'theta', 'omega', 'accel', 'disturbance', 'friction', 'wind',
                'torque', 'pos_meas', 'vel_meas', 'pos_hat', 'vel_hat', 'acc_hat', 'd_hat',
                'ref', 'ref_vel', 'voltage')


def simulate(sc, reference=None, duration=None, progress=None, controller=None,
             reference_obj=None):
    """Run a scenario; return (metrics dict, traces dict of numpy arrays).

    ``controller`` / ``reference_obj`` replace the scenario's controller or
    reference with a given object (same interface)."""
    duration = sc.duration_s if duration is None else float(duration)
    n = int(round(duration * sc.rate_hz))
    loop = ServoLoop(sc, reference, controller, reference_obj)
    tr = {f: np.empty(n) for f in TRACE_FIELDS}
    wall0 = time.perf_counter()
    report_every = max(1, n // 20)
    for k in range(n):
        truth, y, est, ref, u = loop.step()
        row = (truth.t, truth.theta, truth.omega, truth.accel, truth.disturbance,
               truth.friction, truth.wind, truth.torque, y[0], y[1], est.position,
               est.velocity, est.acceleration, est.disturbance, ref[0], ref[1], u)
        for f, v in zip(TRACE_FIELDS, row):
            tr[f][k] = v
        if progress is not None and (k + 1) % report_every == 0:
            progress(k + 1, n)
    wall = time.perf_counter() - wall0
    m = compute_metrics(tr['t'], tr['theta'] - tr['ref'], tr['disturbance'], tr['d_hat'],
                        tr['accel'], tr['acc_hat'], tr['voltage'], sc.settle_s)
    m.update({
        'reference': reference or sc.reference,
        'controller': sc.controller,
        'rate_hz': sc.rate_hz,
        'duration_s': duration,
        'seed': sc.seed,
        'wall_time_s': wall,
        'realtime_factor': duration / wall if wall > 0 else float('inf'),
        'voltage_clamped': loop.plant.clamped,
        'theta_hat_max_abs': float(np.max(np.abs(loop.observer.theta))),
        'copper_energy_J': loop.plant.E_R,
    })
    return m, tr


def format_summary(m):
    return (f"{m['reference']:>8s} {m['rate_hz']:.0f} Hz seed {m['seed']}: "
            f"position error RMS {m['position_error_rms_arcsec']:.5f}\" "
            f"max {m['position_error_max_arcsec']:.5f}\" (t >= {m['settle_s']:g} s); "
            f"disturbance nrmse {m['disturbance_estimate_nrmse']:.3f}, "
            f"acceleration nrmse {m['acceleration_estimate_nrmse']:.3f}, "
            f"voltage RMS {m['voltage_rms']:.2f} V; "
            f"{m['duration_s']:g} s simulated in {m['wall_time_s']:.2f} s wall")


def build_parser(prog='lamost-mount-sim'):
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.split('\n')[0])
    ap.add_argument('--config', help='ROS 2 parameter file (default: config/default.yaml)')
    ap.add_argument('--reference', choices=('sine', 'slope', 'tracking', 'both'),
                    help="'both': the paper's two references, one after the other")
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
                     ('duration_s', args.duration),
                     ('rate_hz', args.rate), ('seed', args.seed),
                     ('settle_s', args.settle)):
        if val is not None:
            over[key] = val
    return load_scenario(args.config or default_config_path(), **over)


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        sc = scenario_from_args(args)
    except ConfigError as exc:
        print(f'lamost-mount-sim: {exc}', file=sys.stderr)
        return 2

    def progress(k, n):
        if not args.quiet:
            print(f'\r  {100 * k // n:3d}% ({k * sc.ts:.1f} s simulated)', end='',
                  file=sys.stderr, flush=True)

    refs = ['sine', 'slope'] if args.reference == 'both' else [sc.reference]
    results = []
    traces = {}
    for ref in refs:
        m, traces[ref] = simulate(sc.replace(reference=ref), progress=progress)
        if not args.quiet:
            print(file=sys.stderr)
        print(format_summary(m))
        results.append(m)
    if args.plot:
        from .plot import write_all
        for path in write_all(sc, args.plot, traces):
            print(f'wrote {path}')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as fh:
            json.dump(results[0] if len(results) == 1 else results, fh, indent=2,
                      sort_keys=True)
            fh.write('\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
