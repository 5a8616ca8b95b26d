"""The parameter schema: every tunable of a run, its default, range and unit.

One schema serves the offline simulator and the ROS nodes: the nodes declare
their parameters from it (``ParameterDescriptor`` with description and range)
and the YAML files in ``config/`` are ROS 2 parameter files
(``node_name: ros__parameters: ...``) that the tools read with
``tools.paramfile.load_scenario`` (through :func:`parse_param_file`). Every rule
between parameters is checked here (:func:`check_cross`), whichever entry point
reads them.

Sections are node names. ``/**`` holds what every node needs (the sample rate,
the physical mount and motor, the encoder noise the observer is designed for);
``plant``, ``observer`` and ``controller`` hold their own parameters.

Units: SI unless the key says otherwise (``*_arcsec`` and ``*_arcsec_s`` are
arcseconds and arcseconds per second, converted on use).
"""
from dataclasses import dataclass
import math

from .units import arcsec_to_rad

COMMON = '/**'
PLANT = 'plant'
OBSERVER = 'observer'
CONTROLLER = 'controller'
SECTIONS = (COMMON, PLANT, OBSERVER, CONTROLLER)


class ConfigError(ValueError):
    """A configuration value was refused; the message names the key."""


@dataclass(frozen=True)
class Param:
    """One parameter: name, section, default, allowed range and meaning."""

    name: str
    section: str
    default: object
    description: str
    unit: str = ''
    lo: float = None            # lower bound (None: unbounded)
    hi: float = None            # upper bound (None: unbounded)
    lo_open: bool = False       # True: lo itself is not allowed
    choices: tuple = None       # for string parameters

    @property
    def kind(self):
        return type(self.default)

    def range_text(self):
        """Human text of the allowed values, used in every error message."""
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.kind is bool:
            return 'true or false'
        if self.kind is str:
            return 'a string'
        lo = '-inf' if self.lo is None else repr(self.lo)
        hi = 'inf' if self.hi is None else repr(self.hi)
        left = '(' if (self.lo is None or self.lo_open) else '['
        right = ')' if self.hi is None else ']'
        what = 'an integer' if self.kind is int else 'a finite number'
        return f'{what} in {left}{lo}, {hi}{right}'

    def validate(self, value):
        """Return ``value`` coerced to this parameter's type, or raise ConfigError."""
        where = f"parameter '{self.name}'"
        if self.kind is bool:
            if not isinstance(value, bool):
                raise ConfigError(f'{where} must be {self.range_text()}, got {value!r}')
            return value
        if self.kind is str:
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                raise ConfigError(f'{where} must be {self.range_text()}, got {value!r}')
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f'{where} must be {self.range_text()}, got {value!r}')
        if self.kind is int:
            if isinstance(value, float):
                if not value.is_integer():
                    raise ConfigError(f'{where} must be {self.range_text()}, got {value!r}')
                value = int(value)
        else:
            value = float(value)
            if not math.isfinite(value):
                raise ConfigError(f'{where} must be {self.range_text()}, got {value!r}')
        if self.lo is not None and (value < self.lo or (self.lo_open and value == self.lo)):
            raise ConfigError(f'{where} must be {self.range_text()}, got {value!r}')
        if self.hi is not None and value > self.hi:
            raise ConfigError(f'{where} must be {self.range_text()}, got {value!r}')
        return value


def _p(name, section, default, description, unit='', lo=None, hi=None,
       lo_open=False, choices=None):
    return Param(name, section, default, description, unit, lo, hi, lo_open, choices)


_POS = dict(lo=0.0, lo_open=True)      # strictly positive
_NONNEG = dict(lo=0.0)                 # zero or more

PARAMS = (
    # --- shared by every node -------------------------------------------
    _p('rate_hz', COMMON, 1000.0, 'sample rate of encoder, observer and controller',
       'Hz', lo=10.0, hi=20000.0),
    _p('seed', COMMON, 1, 'seed of every random source (wind, encoder noise)', '',
       lo=0, hi=2**32 - 1),
    _p('duration_s', COMMON, 20.0, 'length of a run in simulated time', 's', lo=0.0,
       lo_open=True, hi=1.0e6),
    _p('settle_s', COMMON, 5.0, 'metrics are computed over t >= settle_s', 's', lo=0.0,
       hi=1.0e6),
    _p('J_load', COMMON, 3.0e5, 'azimuth load inertia about its axis', 'kg*m^2',
       hi=1.0e9, **_POS),
    _p('gear_ratio', COMMON, 100.0, 'N: motor speed / load speed (friction drive ratio)',
       '', hi=1.0e5, **_POS),
    _p('J_motor', COMMON, 0.2, 'motor rotor inertia', 'kg*m^2', hi=1.0e4, **_NONNEG),
    _p('Kt', COMMON, 10.0, 'motor torque constant', 'N*m/A', hi=1.0e4, **_POS),
    _p('Ke', COMMON, 10.0, 'motor back-EMF constant', 'V*s/rad', hi=1.0e4, **_POS),
    _p('R', COMMON, 2.0, 'armature resistance', 'ohm', hi=1.0e4, **_POS),
    _p('L', COMMON, 0.01, 'armature inductance', 'H', hi=100.0, **_POS),
    _p('voltage_limit', COMMON, 48.0, 'drive voltage limit |u| <= voltage_limit', 'V',
       hi=1.0e4, **_POS),
    _p('position_noise_arcsec', COMMON, 0.001, 'encoder position white noise, 1 sigma',
       'arcsec', hi=3600.0, **_NONNEG),
    _p('velocity_noise_model', COMMON, 'differencing',
       "'differencing': velocity noise sigma = sqrt(2)*position sigma*rate_hz "
       "(as if differenced from position); 'white': velocity_noise_arcsec_s",
       choices=('differencing', 'white')),
    _p('velocity_noise_arcsec_s', COMMON, 1.4142135623730951,
       "velocity white noise, 1 sigma, used when velocity_noise_model is 'white'",
       'arcsec/s', hi=1.0e6, **_NONNEG),
    _p('axis', COMMON, 'azimuth',
       "the mount axis this loop drives: its star track, its own random streams, its "
       "per-axis parameters (altitude.NAME); 'altitude' adds the unbalance torque",
       choices=('azimuth', 'altitude')),
    _p('axes', COMMON, '',
       "the axes the graph drives, each its own loop in the same three nodes: "
       "'azimuth,altitude' both (one joint each on every topic), '' the one named by axis",
       choices=('', 'azimuth', 'altitude', 'azimuth,altitude')),
    _p('mode', COMMON, 'lockstep',
       "ROS graph timing: 'lockstep' (the plant steps when the command for the sample "
       "arrived; reproducible) or 'realtime' (the plant runs on the wall clock)",
       choices=('lockstep', 'realtime')),
    _p('command_delay_steps', COMMON, 0,
       'offline simulator and lockstep plant: a command answering sample k is applied '
       'over [t_k+D, t_k+D+1) (realtime has at least 1 by transport)', 'samples',
       lo=0, hi=100),
    _p('delay_compensation', COMMON, False,
       'observer publishes its prediction delay_compensation_steps samples ahead (over the '
       'voltages already applied or sent) and the controller tracks k(t_k+D): for a loop '
       'whose commands act D samples late'),
    _p('delay_compensation_steps', COMMON, 1,
       'D of delay_compensation: the samples from an encoder sample to the tick its command '
       'acts at (lockstep and offline: command_delay_steps = D)', 'samples', lo=1, hi=100),
    _p('command_drop_probability', COMMON, 0.0,
       'fault injection: each command is lost with this probability (the drive holds the '
       'last command that arrived); seeded, see docs/robustness.md', '', lo=0.0, hi=0.9),
    _p('command_extra_delay_s', COMMON, 0.0,
       'fault injection: extra transport delay of every command (whole samples in '
       'lockstep and offline)', 's', lo=0.0, hi=1.0),
    _p('encoder_position_limit_arcsec', COMMON, 1.3e6,
       'an encoder position beyond +-limit is refused as absurd (azimuth range +-360 deg)',
       'arcsec', hi=1.0e9, **_POS),
    _p('encoder_speed_limit_arcsec_s', COMMON, 3.6e4,
       'an encoder velocity, or a position jump per sample, beyond this speed is refused '
       'as absurd (10 deg/s)', 'arcsec/s', hi=1.0e9, **_POS),
    # --- plant ------------------------------------------------------------
    _p('substeps', PLANT, 10, 'RK4 integration sub-steps per sample', '', lo=1, hi=1000),
    _p('mismatch_J', PLANT, 1.0, 'true inertia / nominal (model) inertia (robustness case)',
       '', lo=0.1, hi=10.0),
    _p('mismatch_Kt', PLANT, 1.0, 'true Kt / nominal, applied to Ke too (equal in SI for a '
       'DC motor; robustness case)', '',
       lo=0.1, hi=10.0),
    _p('mismatch_R', PLANT, 1.0, 'true resistance / nominal (robustness case)', '',
       lo=0.1, hi=10.0),
    _p('structural_mode_hz', PLANT, 0.0,
       'structural mode of the load against the driven wheel (0: rigid; robustness case)',
       'Hz', hi=1000.0, **_NONNEG),
    _p('structural_mode_fraction', PLANT, 0.3, 'share of J_load in the structural mode', '',
       lo=0.01, hi=0.99),
    _p('structural_mode_damping', PLANT, 0.02, 'damping ratio of the structural mode', '',
       hi=1.0, **_NONNEG),
    _p('voltage_rate_limit', COMMON, 0.0,
       'drive slew-rate limit |du/dt| (0: off); applied after clamping (the observer '
       'then takes the applied voltage from the plant, not the command)', 'V/s', hi=1.0e9,
       **_NONNEG),
    _p('command_timeout_periods', PLANT, 20,
       'realtime: with no valid command for this many samples the drive goes to its safe '
       'state (0 V) until commands return', 'samples', lo=1, hi=100000),
    _p('absurd_command_factor', PLANT, 10.0,
       'a command beyond factor * voltage_limit is refused as absurd (below it is clamped)',
       '', lo=1.0, hi=1.0e6),
    _p('checkpoint_file', PLANT, '',
       "the plant saves its whole state here every checkpoint_every samples; if the file "
       "exists at start-up it resumes from it (a restarted plant node, see docs/robustness.md); '' "
       'off'),
    _p('checkpoint_every', PLANT, 100, 'samples between two checkpoints (at most the 1000 '
       "commands of the controller's history that a resumed plant replays)", 'samples', lo=1,
       hi=1000),
    _p('clock_every', PLANT, 1, '/clock is published every clock_every samples', 'samples',
       lo=1, hi=100000),
    _p('evaluation_batch', COMMON, 1,
       'samples per message on /mount/truth and /mount/reference (a JointTrajectory of that '
       'many points, point i at the header stamp + time_from_start); more than 1 spares the '
       'graph two messages per sample (docs/topics.md)', 'samples', lo=1, hi=100),
    _p('start_gate', PLANT, False,
       'the run also waits for a message on /mount/start (the launcher sends it once its '
       'recorder has matched every writer, so it misses no sample)'),
    _p('initial_position_arcsec', PLANT, 0.0, 'load position at t = 0', 'arcsec',
       lo=-1.3e6, hi=1.3e6),
    _p('encoder_resolution_arcsec', PLANT, 0.0, 'encoder quantisation step (0: none)',
       'arcsec', hi=3600.0, **_NONNEG),
    _p('friction_enabled', PLANT, True, 'LuGre friction on (Eq. 3)'),
    _p('Fc', PLANT, 300.0, 'LuGre Coulomb friction (load side)', 'N*m', **_NONNEG,
       hi=1.0e7),
    _p('Fs', PLANT, 400.0, 'LuGre static (break-away) friction (load side), >= Fc', 'N*m',
       **_NONNEG, hi=1.0e7),
    _p('stribeck_velocity', PLANT, 2.0e-5, 'LuGre Stribeck velocity', 'rad/s', hi=10.0,
       **_POS),
    _p('sigma0', PLANT, 3.0e8, 'LuGre bristle stiffness (load side)', 'N*m/rad',
       hi=1.0e14, **_POS),
    _p('sigma1', PLANT, 2.0e6, 'LuGre bristle damping (load side)', 'N*m*s/rad',
       hi=1.0e12, **_NONNEG),
    _p('sigma2', PLANT, 1.0e5, 'LuGre viscous friction (load side)', 'N*m*s/rad',
       hi=1.0e12, **_NONNEG),
    _p('wind_enabled', PLANT, True, 'wind torque on (Eqs. 1-2)'),
    _p('wind_constant_torque', PLANT, 200.0,
       'Davenport constant part C_T*q*A*D (Eq. 1), load side', 'N*m', lo=-1.0e7, hi=1.0e7),
    _p('wind_gust_amplitude', PLANT, 300.0,
       'time-varying part (Eq. 2): uniform random in +-amplitude (paper, Sec. 5)', 'N*m',
       **_NONNEG, hi=1.0e7),
    _p('wind_hold_s', PLANT, 0.01, 'the gust torque is redrawn every wind_hold_s', 's',
       hi=3600.0, **_POS),
    _p('altitude_unbalance_nm', PLANT, 500.0,
       "axis 'altitude': m*g*r of the residual unbalance; load torque -m g r cos(alt), "
       'part of the disturbance', 'N*m', hi=1.0e6, **_NONNEG),
    _p('altitude_start_deg', PLANT, 45.0,
       "axis 'altitude': the altitude at t = 0 (a star run sets it from the track)", 'deg',
       lo=0.0, hi=90.0),
    _p('cogging_amplitude', PLANT, 0.05,
       'unmodeled dynamics Delta: motor cogging torque amplitude (motor shaft)', 'N*m',
       **_NONNEG, hi=1.0e4),
    _p('cogging_periods', PLANT, 36, 'cogging periods per motor revolution', '', lo=1,
       hi=10000),
    # --- observer ---------------------------------------------------------
    _p('regressor', OBSERVER, 'scaled',
       "disturbance model: 'scaled' (noise-aware default: [1, v_hat/v_scale]), "
       "'constant' ([1]) or 'paper' (Eq. 13 on measured states, raw SI)",
       choices=('scaled', 'constant', 'paper')),
    _p('adaptation', OBSERVER, 'nlms',
       "'nlms': normalised gradient; 'gradient': Eq. 20 law dtheta/dt = Gamma*(C xi)' e",
       choices=('nlms', 'gradient')),
    _p('adaptation_rate', OBSERVER, 0.1,
       'nlms: step mu in (0, 2); gradient: Gamma (scalar times identity)', '',
       hi=1.0e30, **_POS),
    _p('adaptation_regularisation', OBSERVER, 1.0,
       'nlms: nu in mu*M^T e/(nu + |M|^2), in units of noise variance', '', hi=1.0e30,
       **_NONNEG),
    _p('leakage', OBSERVER, 0.01, 'sigma-modification rate pulling theta_hat to 0',
       '1/s', hi=1.0e4, **_NONNEG),
    _p('theta_bound', OBSERVER, 100.0,
       'projection: each theta_hat component kept in +-theta_bound', 'N*m', hi=1.0e12,
       **_POS),
    _p('velocity_scale', OBSERVER, 5.0e-5, "v_scale of the 'scaled' regressor", 'rad/s',
       hi=10.0, **_POS),
    _p('process_noise', OBSERVER, 3.0,
       'Kalman design of the output-injection gain: white torque noise per sample '
       '(motor shaft), 1 sigma', 'N*m', hi=1.0e6, **_POS),
    _p('use_velocity', OBSERVER, True,
       'use the measured velocity as a second output (weighted by its noise)'),
    _p('encoder_drop_probability', OBSERVER, 0.0,
       'fault injection: each encoder sample is lost on its way to the observer with this '
       'probability (a step without correction); seeded, see docs/robustness.md', '', lo=0.0,
       hi=0.9),
    _p('encoder_extra_delay_s', OBSERVER, 0.0,
       'fault injection: extra transport delay of the encoder samples (corrected late, '
       'propagated to the present; whole samples in lockstep and offline)', 's',
       lo=0.0, hi=1.0),
    _p('observer_outage_start_s', OBSERVER, 0.0,
       'offline simulator fault: the observer is lost from this time (0 with '
       'observer_outage_s = 0: none); in the graph kill the node instead', 's',
       hi=1.0e6, **_NONNEG),
    _p('observer_outage_s', OBSERVER, 0.0,
       'offline simulator fault: length of the observer outage; it restarts fresh after',
       's', hi=1.0e6, **_NONNEG),
    # --- controller -------------------------------------------------------
    _p('reference', CONTROLLER, 'sine', "'sine' 10\"sin t + 10\", 'slope' 1\"t + 1\", "
       "'tracking' constant-rate ramp, 'star' a star's track on axis (astropy, offline)",
       choices=('sine', 'slope', 'tracking', 'star')),
    _p('sine_amplitude_arcsec', CONTROLLER, 10.0, 'sine reference amplitude', 'arcsec',
       lo=-1.0e6, hi=1.0e6),
    _p('sine_offset_arcsec', CONTROLLER, 10.0, 'sine reference offset', 'arcsec',
       lo=-1.3e6, hi=1.3e6),
    _p('sine_omega', CONTROLLER, 1.0, 'sine reference angular frequency', 'rad/s',
       hi=1.0e3, **_POS),
    _p('slope_rate_arcsec_s', CONTROLLER, 1.0, 'slope reference rate', 'arcsec/s',
       lo=-1.0e6, hi=1.0e6),
    _p('slope_offset_arcsec', CONTROLLER, 1.0, 'slope reference offset', 'arcsec',
       lo=-1.3e6, hi=1.3e6),
    _p('tracking_rate_arcsec_s', CONTROLLER, 15.041, 'tracking ramp rate (sidereal: 15.041)',
       'arcsec/s', lo=-1.0e6, hi=1.0e6),
    _p('tracking_offset_arcsec', CONTROLLER, 0.0, 'tracking ramp offset', 'arcsec',
       lo=-1.3e6, hi=1.3e6),
    _p('star_target', CONTROLLER, 'Capella',
       "reference 'star': a catalogue name (core/sky/catalogue.py), 'RA,DEC' (ICRS, deg) or "
       "'zenith_pass' (a star culminating 1 deg from the zenith mid-run)"),
    _p('star_start_utc', CONTROLLER, '2026-12-16T13:00:00',
       "reference 'star': UTC instant of t = 0, ISO 8601"),
    _p('star_refraction', CONTROLLER, False,
       "reference 'star': atmospheric refraction in the altitude (standard atmosphere)"),
    _p('star_step_s', CONTROLLER, 1.0,
       "reference 'star': astropy sample step, interpolated in between", 's', lo=0.01,
       hi=60.0),
    _p('site', CONTROLLER, 'xinglong',
       "observing site: 'xinglong' (40.3958 N, 117.5775 E, 960 m), 'lenghu' (38.6068 N, "
       "93.8961 E, 4200 m) or 'custom' (site_latitude_deg, ...)",
       choices=('xinglong', 'lenghu', 'custom')),
    _p('site_latitude_deg', CONTROLLER, 40.3958, "site 'custom': geodetic latitude", 'deg',
       lo=-90.0, hi=90.0),
    _p('site_longitude_deg', CONTROLLER, 117.5775, "site 'custom': longitude, east positive",
       'deg', lo=-180.0, hi=360.0),
    _p('site_height_m', CONTROLLER, 960.0, "site 'custom': height above the ellipsoid", 'm',
       lo=-500.0, hi=9000.0),
    _p('mount_max_rate_deg_s', CONTROLLER, 1.0,
       'rate limit of either axis: a star track that needs more is refused', 'deg/s',
       hi=100.0, **_POS),
    _p('mount_max_accel_deg_s2', CONTROLLER, 0.5,
       'acceleration limit of either axis: a star track that needs more is refused',
       'deg/s^2', hi=100.0, **_POS),
    _p('mount_max_altitude_deg', CONTROLLER, 90.0,
       'highest altitude the mount points at: a star track that goes higher is refused',
       'deg', lo=1.0, hi=90.0),
    _p('mount_min_altitude_deg', CONTROLLER, 10.0,
       'lowest altitude the mount points at: a star track that goes lower is refused', 'deg',
       lo=0.0, hi=89.0),
    _p('controller', CONTROLLER, 'hosm',
       "'hosm' (Eq. 12 fed by the adaptive observer), 'hosm_true_accel' (HOSM fed the true "
       "acceleration: the observer's upper bound; the node reads /mount/truth), 'hosm_levant' "
       "(HOSM fed by Levant's differentiator on the encoder), 'pip' (PI-P cascade), 'pid', "
       "'smc' (boundary-layer sliding mode); see core/control/factory.py",
       choices=('hosm', 'hosm_true_accel', 'hosm_levant', 'pip', 'pid', 'smc')),
    _p('baseline_tuning', CONTROLLER, 'robust',
       "gain preset of pip/pid/smc: 'robust' (phase margin >= 30 deg), 'aggressive' "
       "(grid optimum, < 10 deg) or, pip only, 'loop_shaped' (lamost-mount-design: "
       'sensitivity peak <= 2, robust to a sample of delay and to the mismatch, with '
       'reference feed-forward)', choices=('robust', 'aggressive', 'loop_shaped')),
    _p('levant_lipschitz', CONTROLLER, 12.0, "Levant differentiator constant L >= |s'''|",
       'rad/s^3', hi=1.0e6, **_POS),
    _p('hosm_law', CONTROLLER, 'levant',
       "'levant': Eq. 12 (Levant 2003 nested sign); 'quasi_continuous': Levant 2005 "
       "(continuous away from the origin: about half the error when sampled)",
       choices=('levant', 'quasi_continuous')),
    _p('hosm_gain', CONTROLLER, 24.0, 'a in Eq. 12: voltage magnitude, <= voltage_limit',
       'V', hi=1.0e4, **_POS),
    _p('hosm_beta1', CONTROLLER, 1.0, 'inner coefficient (1 in Eq. 12)', '', hi=1.0e6,
       **_POS),
    _p('hosm_beta2', CONTROLLER, 2.0, 'outer coefficient (2 in Eq. 12)', '', hi=1.0e6,
       **_POS),
    _p('degraded_law', CONTROLLER, 'levant',
       "law while the observer's estimate is stale: 'levant' (HOSM on Levant's "
       "differentiator of the encoder), 'pid' (robust PID on the encoder) or 'zero' (0 V); "
       'see docs/robustness.md', choices=('levant', 'pid', 'zero')),
    _p('observer_timeout_periods', CONTROLLER, 5,
       'realtime: no estimate for this many encoder samples -> degraded law (lockstep: '
       "four re-sends of a sample by the plant)", 'samples', lo=1, hi=100000),
    _p('observer_recovery_periods', CONTROLLER, 500,
       "the nominal law takes over again on a fresh estimate of this age (the observer's "
       'current estimate has run this many samples; offline: this many fresh in a row)',
       'samples', lo=1, hi=1000000),
    _p('position_source', CONTROLLER, 'observer',
       "s = theta - k(t) with theta from the 'observer' (filtered) or 'measured' encoder",
       choices=('observer', 'measured')),
)

SCHEMA = {p.name: p for p in PARAMS}
assert len(SCHEMA) == len(PARAMS), 'parameter names must be unique'


def params_of(section):
    """Parameters a node declares: the shared ones plus its own section's."""
    return [p for p in PARAMS if p.section in (COMMON, section)]


def defaults():
    """Dictionary of every parameter at its default."""
    return {p.name: p.default for p in PARAMS}


#: what a run with more than one axis cannot have yet: the injected link faults (a
#: lost message loses every axis's sample, the offline loops of the axes are separate)
SINGLE_AXIS_ONLY = ('command_drop_probability', 'command_extra_delay_s',
                    'encoder_drop_probability', 'encoder_extra_delay_s')


def check_axes(values):
    """Two axes: none of SINGLE_AXIS_ONLY set (ConfigError naming it)."""
    if ',' not in values['axes']:
        return
    for key in SINGLE_AXIS_ONLY:
        if values[key] != SCHEMA[key].default:
            raise ConfigError(f"parameter '{key}' must be {SCHEMA[key].default!r} with "
                              f"axes {values['axes']!r} (injected link faults are "
                              f'single-axis only), got {values[key]!r}')


def check_cross(values):
    """Constraints between parameters; raise ConfigError naming the key."""
    check_axes(values)
    if values['Fs'] < values['Fc']:
        raise ConfigError(f"parameter 'Fs' must be >= Fc ({values['Fc']!r}), got "
                          f"{values['Fs']!r}")
    if values['hosm_gain'] > values['voltage_limit']:
        raise ConfigError(f"parameter 'hosm_gain' must be in (0, voltage_limit="
                          f"{values['voltage_limit']!r}], got {values['hosm_gain']!r}")
    if values['adaptation'] == 'nlms' and values['adaptation_rate'] >= 2.0:
        raise ConfigError("parameter 'adaptation_rate' must be in (0, 2) with "
                          f"adaptation 'nlms', got {values['adaptation_rate']!r}")
    if values['delay_compensation'] and values['mode'] == 'lockstep' \
            and values['command_delay_steps'] != values['delay_compensation_steps']:
        raise ConfigError("parameter 'delay_compensation' needs command_delay_steps = "
                          f"delay_compensation_steps ({values['delay_compensation_steps']!r}) "
                          'in lockstep mode (it predicts that many samples ahead), got '
                          f"command_delay_steps={values['command_delay_steps']!r}")
    if values['delay_compensation'] and values['position_source'] == 'measured':
        raise ConfigError("parameter 'position_source' must be 'observer' with "
                          'delay_compensation (the measured position is a sample old)')
    if values['delay_compensation'] and values['controller'] in ('hosm_true_accel',
                                                                 'hosm_levant'):
        raise ConfigError(f"parameter 'controller' {values['controller']!r} works without "
                          'delay_compensation only (its inputs are not predicted)')
    if values['evaluation_batch'] > 1 and values['controller'] == 'hosm_true_accel':
        raise ConfigError("parameter 'evaluation_batch' must be 1 with controller "
                          "'hosm_true_accel' (it reads /mount/truth every sample), got "
                          f"{values['evaluation_batch']!r}")
    faults = ('command_drop_probability', 'command_extra_delay_s', 'encoder_drop_probability',
              'encoder_extra_delay_s')
    if values['delay_compensation'] and any(values[f] > 0 for f in faults):
        raise ConfigError("parameter 'delay_compensation' works without injected faults only "
                          f"({', '.join(faults)} = 0): it predicts a fixed delay")
    if values['baseline_tuning'] == 'loop_shaped' and values['controller'] != 'pip':
        raise ConfigError("parameter 'baseline_tuning' 'loop_shaped' exists for controller "
                          f"'pip' only, got controller {values['controller']!r}")
    if values['reference'] == 'star':
        check_star(values)
    if values['settle_s'] >= values['duration_s']:
        raise ConfigError(f"parameter 'settle_s' must be < duration_s "
                          f"({values['duration_s']!r}), got {values['settle_s']!r}")



def check_star(values):
    """The star reference's text parameters parse (no astropy needed)."""
    from datetime import datetime
    from .sky.catalogue import parse_target
    try:
        parse_target(values['star_target'])
    except ValueError as exc:
        raise ConfigError(f"parameter 'star_target' must be {exc}") from None
    try:
        datetime.fromisoformat(values['star_start_utc'])
    except ValueError:
        raise ConfigError("parameter 'star_start_utc' must be an ISO 8601 UTC instant "
                          f"(e.g. 2026-12-16T13:00:00), got {values['star_start_utc']!r}") from None

#: the axes of the mount, and the parameters each may set for itself
#: (``altitude.J_load`` in a flat dict, ``altitude: {J_load: ...}`` in a file)
AXES = ('azimuth', 'altitude')
AXIS_PARAMS = frozenset((
    'J_load', 'gear_ratio', 'J_motor', 'Kt', 'Ke', 'R', 'L', 'voltage_limit',
    'position_noise_arcsec', 'velocity_noise_arcsec_s', 'friction_enabled', 'Fc', 'Fs',
    'stribeck_velocity', 'sigma0', 'sigma1', 'sigma2', 'wind_enabled', 'wind_constant_torque',
    'wind_gust_amplitude', 'wind_hold_s', 'cogging_amplitude', 'cogging_periods',
    'altitude_unbalance_nm', 'altitude_start_deg', 'process_noise', 'controller',
    'baseline_tuning', 'hosm_law', 'hosm_gain', 'hosm_beta1', 'hosm_beta2'))


def axis_key(key, val):
    """(``'altitude.J_load'``, validated value) of a per-axis key, or ConfigError."""
    axis, _, name = key.partition('.')
    if axis not in AXES or name not in AXIS_PARAMS:
        raise ConfigError(f"unknown parameter '{key}' (per-axis: AXIS.NAME with AXIS one of "
                          f"{', '.join(AXES)} and NAME one of {', '.join(sorted(AXIS_PARAMS))})")
    try:
        return key, SCHEMA[name].validate(val)
    except ConfigError as exc:
        raise ConfigError(str(exc).replace(f"'{name}'", f"'{key}'", 1)) from None


class Scenario:
    """A validated, complete set of parameter values (attribute access), and the
    per-axis values (``altitude.NAME``) that :meth:`for_axis` applies."""

    def __init__(self, values=None, **overrides):
        merged, per_axis = defaults(), {}
        for src in (values or {}), overrides:
            for key, val in src.items():
                if '.' in key:
                    per_axis.update([axis_key(key, val)])
                elif key not in SCHEMA:
                    raise ConfigError(f"unknown parameter '{key}'")
                else:
                    merged[key] = SCHEMA[key].validate(val)
        check_cross(merged)
        self._values = merged
        self._per_axis = per_axis
        for axis in {k.partition('.')[0] for k in per_axis}:
            self.for_axis(axis)                  # each axis's set is checked too

    def for_axis(self, axis):
        """This scenario as the loop of ``axis`` runs it: its per-axis values applied."""
        own = {k.partition('.')[2]: v for k, v in self._per_axis.items()
               if k.partition('.')[0] == axis}
        try:
            return Scenario(self._values, **own, axis=axis, axes='')
        except ConfigError as exc:
            raise ConfigError(f'axis {axis}: {exc}') from None

    @property
    def axis_names(self):
        """The axes of the run, in the mount's order (``axes``, else ``axis``)."""
        return tuple(self.axes.split(',')) if self.axes else (self.axis,)

    def axis_scenarios(self):
        """One scenario per axis of the run (:meth:`for_axis`), in order."""
        return [self.for_axis(a) for a in self.axis_names]

    def per_axis(self):
        """The per-axis values, ``{'altitude.J_load': ...}``."""
        return dict(self._per_axis)

    def __getattr__(self, name):
        try:
            return self.__dict__['_values'][name]
        except KeyError:
            raise AttributeError(name) from None

    def as_dict(self):
        return dict(self._values)

    def replace(self, **overrides):
        """A new Scenario with some values changed (validated)."""
        return Scenario({**self._values, **self._per_axis}, **overrides)

    # derived quantities ---------------------------------------------------
    @property
    def ts(self):
        """Sample period [s]."""
        return 1.0 / self.rate_hz

    @property
    def n_steps(self):
        """Samples in a run."""
        return int(round(self.duration_s * self.rate_hz))

    @property
    def lead(self):
        """Samples from an encoder sample to the stamp of what answers it: the
        estimate and the command of sample k are stamped k + lead (the time they are
        for): delay_compensation_steps with delay compensation, else 0."""
        return self.delay_compensation_steps if self.delay_compensation else 0

    @property
    def J_eq(self):
        """Inertia reflected to the motor shaft, J_load/N^2 + J_motor [kg*m^2]."""
        return self.J_load / self.gear_ratio ** 2 + self.J_motor

    @property
    def position_noise(self):
        """Encoder position noise, 1 sigma [rad]."""
        return arcsec_to_rad(self.position_noise_arcsec)

    @property
    def velocity_noise(self):
        """Encoder velocity noise, 1 sigma [rad/s]."""
        if self.velocity_noise_model == 'differencing':
            return math.sqrt(2.0) * self.position_noise * self.rate_hz
        return arcsec_to_rad(self.velocity_noise_arcsec_s)


def parse_param_file(data):
    """Flatten a ROS 2 parameter-file mapping into ``{name: value}``.

    ``data`` is the loaded YAML: ``{section: {'ros__parameters': {...}}}``.
    Sections must be ``/**`` or a node name of this package. A shared key
    stands in ``/**`` only (so every node sees the same mount); a node's own
    key stands in its section or in ``/**``.
    """
    if not isinstance(data, dict):
        raise ConfigError('a parameter file must map node names to '
                          "{'ros__parameters': {...}}")
    flat = {}
    for section, body in data.items():
        if section not in SECTIONS:
            raise ConfigError(f"unknown section '{section}' (allowed: "
                              f"{', '.join(SECTIONS)})")
        if not isinstance(body, dict) or set(body) != {'ros__parameters'}:
            raise ConfigError(f"section '{section}' must hold exactly 'ros__parameters'")
        params = body['ros__parameters'] or {}
        if not isinstance(params, dict):
            raise ConfigError(f"section '{section}': ros__parameters must be a mapping")
        for key, val in params.items():
            if key in AXES and isinstance(val, dict):
                flat.update(axis_key(f'{key}.{name}', v) for name, v in val.items())
                continue
            if key not in SCHEMA:
                raise ConfigError(f"unknown parameter '{key}' in section '{section}'")
            home = SCHEMA[key].section
            if section != home and section != COMMON:
                raise ConfigError(f"parameter '{key}' belongs to section '{home}', "
                                  f"not '{section}'")
            flat[key] = val
    return flat


def _yaml_float(x):
    """A float literal that YAML 1.1 (PyYAML) and rcl both read as a double."""
    text = repr(float(x))
    mant, _, exp = text.partition('e')
    if '.' not in mant:
        mant += '.0'
    return mant + ('e' + exp if exp else '')


def to_param_file(values, with_comments=True):
    """ROS 2 parameter-file YAML text for ``values`` (a dict or Scenario).

    Every key is written in its home section, so the file can be passed to
    each node with ``--ros-args --params-file`` and read back by
    :func:`load_scenario`.
    """
    if isinstance(values, Scenario):
        values = {**values.as_dict(), **values.per_axis()}
    lines = []
    for section in SECTIONS:
        params = [p for p in PARAMS if p.section == section and p.name in values]
        per_axis = {axis: [(p, values[f'{axis}.{p.name}']) for p in PARAMS
                           if p.section == section and f'{axis}.{p.name}' in values]
                    for axis in AXES}
        if not params and not any(per_axis.values()):
            continue
        lines.append(f"{section if section != COMMON else repr(COMMON)}:")
        lines.append('  ros__parameters:')
        for p in params:
            if with_comments:
                unit = f' [{p.unit}]' if p.unit else ''
                lines.append(f'    # {p.description}{unit}; {p.range_text()}')
            lines.append(f'    {p.name}: {_yaml_value(values[p.name])}')
        for axis, items in per_axis.items():
            if items:
                lines.append(f'    {axis}:')
                lines.extend(f'      {p.name}: {_yaml_value(v)}' for p, v in items)
    return '\n'.join(lines) + '\n'


def _yaml_value(val):
    if isinstance(val, bool):
        return 'true' if val else 'false'
    if isinstance(val, str):
        return repr(val)
    if isinstance(val, float):
        return _yaml_float(val)
    return str(val)
