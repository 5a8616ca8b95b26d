# lamost_mount default scenario: the paper's setting (see README, "The scenario").
# ROS 2 parameter file: pass to the nodes with --ros-args --params-file, or to
# lamost-mount-sim / lamost-mount-launch with --config. Units: SI unless the key says.
'/**':
  ros__parameters:
    # sample rate of encoder, observer and controller [Hz]; a finite number in [10.0, 20000.0]
    rate_hz: 1000.0
    # seed of every random source (wind, encoder noise); an integer in [0, 4294967295]
    seed: 1
    # length of a run in simulated time [s]; a finite number in (0.0, 1000000.0]
    duration_s: 20.0
    # metrics are computed over t >= settle_s [s]; a finite number in [0.0, 1000000.0]
    settle_s: 5.0
    # the mount axis this loop drives: its star track, its own random streams, its per-axis parameters (altitude.NAME); 'altitude' adds the unbalance torque; one of 'azimuth', 'altitude'
    axis: 'azimuth'
    # the axes the graph drives, each its own loop in the same three nodes: 'azimuth,altitude' both (one joint each on every topic), '' the one named by axis; one of '', 'azimuth', 'altitude', 'azimuth,altitude'
    axes: ''
    # ROS graph timing: 'lockstep' (the plant steps when the command for the sample arrived; reproducible) or 'realtime' (the plant runs on the wall clock); one of 'lockstep', 'realtime'
    mode: 'lockstep'
    # offline simulator and lockstep plant: a command answering sample k is applied over [t_k+D, t_k+D+1) (realtime has at least 1 by transport) [samples]; an integer in [0, 100]
    command_delay_steps: 0
    # observer publishes its prediction delay_compensation_steps samples ahead (over the voltages already applied or sent) and the controller tracks k(t_k+D): for a loop whose commands act D samples late; true or false
    delay_compensation: false
    # D of delay_compensation: the samples from an encoder sample to the tick its command acts at (lockstep and offline: command_delay_steps = D) [samples]; an integer in [1, 100]
    delay_compensation_steps: 1
    # fault injection: each command is lost with this probability (the drive holds the last command that arrived); seeded, see docs/robustness.md; a finite number in [0.0, 0.9]
    command_drop_probability: 0.0
    # fault injection: extra transport delay of every command (whole samples in lockstep and offline) [s]; a finite number in [0.0, 1.0]
    command_extra_delay_s: 0.0
    # an encoder position beyond +-limit is refused as absurd (azimuth range +-360 deg) [arcsec]; a finite number in (0.0, 1000000000.0]
    encoder_position_limit_arcsec: 1300000.0
    # an encoder velocity, or a position jump per sample, beyond this speed is refused as absurd (10 deg/s) [arcsec/s]; a finite number in (0.0, 1000000000.0]
    encoder_speed_limit_arcsec_s: 36000.0
    # samples per message on /mount/truth and /mount/reference (a JointTrajectory of that many points, point i at the header stamp + time_from_start); more than 1 spares the graph two messages per sample (docs/topics.md) [samples]; an integer in [1, 100]
    evaluation_batch: 1
    # azimuth load inertia about its axis [kg*m^2]; a finite number in (0.0, 1000000000.0]
    J_load: 300000.0
    # N: motor speed / load speed (friction drive ratio); a finite number in (0.0, 100000.0]
    gear_ratio: 100.0
    # motor rotor inertia [kg*m^2]; a finite number in [0.0, 10000.0]
    J_motor: 0.2
    # motor torque constant [N*m/A]; a finite number in (0.0, 10000.0]
    Kt: 10.0
    # motor back-EMF constant [V*s/rad]; a finite number in (0.0, 10000.0]
    Ke: 10.0
    # armature resistance [ohm]; a finite number in (0.0, 10000.0]
    R: 2.0
    # armature inductance [H]; a finite number in (0.0, 100.0]
    L: 0.01
    # drive voltage limit |u| <= voltage_limit [V]; a finite number in (0.0, 10000.0]
    voltage_limit: 48.0
    # drive slew-rate limit |du/dt| (0: off); applied after clamping (the observer then takes the applied voltage from the plant, not the command) [V/s]; a finite number in [0.0, 1000000000.0]
    voltage_rate_limit: 0.0
    # 'voltage': the controller commands the armature voltage (the paper's drive); 'current': the servo amplifier closes a PI current loop (current_loop_hz, current_loop_bandwidth_hz) and the controller commands the motor-shaft torque on /mount/drive_torque; one of 'voltage', 'current'
    drive_mode: 'voltage'
    # drive_mode 'current': the current loop's closed-loop -3 dB bandwidth (PI on the measured current, R*i and back-EMF fed forward) [Hz]; a finite number in (0.0, 10000.0]
    current_loop_bandwidth_hz: 600.0
    # the amplifier's peak current: its current loop clamps the reference here (drive_mode 'current'; the torque limit Kt * current_limit) [A]; a finite number in (0.0, 10000.0]
    current_limit: 20.0
    # current sensor white noise, 1 sigma (both drive modes: the measured current on /mount/encoder effort) [A]; a finite number in [0.0, 100.0]
    current_noise_a: 0.03
    # encoder position white noise, 1 sigma [arcsec]; a finite number in [0.0, 3600.0]
    position_noise_arcsec: 0.001
    # 'differencing': independent velocity noise of sigma = sqrt(2)*position sigma*rate_hz (as if differenced from position); 'white': independent, velocity_noise_arcsec_s; 'differenced': the velocity is the difference of the measured positions over the sample period (correlated with the position noise; 0 at sample 0); one of 'differencing', 'white', 'differenced'
    velocity_noise_model: 'differencing'
    # velocity white noise, 1 sigma, used when velocity_noise_model is 'white' [arcsec/s]; a finite number in [0.0, 1000000.0]
    velocity_noise_arcsec_s: 1.4142135623730951
    # LuGre friction on (Eq. 3); true or false
    friction_enabled: true
    # LuGre Coulomb friction (load side) [N*m]; a finite number in [0.0, 10000000.0]
    Fc: 300.0
    # LuGre Stribeck velocity [rad/s]; a finite number in (0.0, 10.0]
    stribeck_velocity: 2.0e-05
    # LuGre viscous friction (load side) [N*m*s/rad]; a finite number in [0.0, 1000000000000.0]
    sigma2: 100000.0
    # axis 'altitude': m*g*r of the residual unbalance; load torque -m g r cos(alt), part of the disturbance [N*m]; a finite number in [0.0, 1000000.0]
    altitude_unbalance_nm: 500.0
    # axis 'altitude': the altitude at t = 0 (a star run sets it from the track) [deg]; a finite number in [0.0, 90.0]
    altitude_start_deg: 45.0
    # the drive is operated (docs/operations.md): the axis starts switched off with its brake engaged and moves only as the operations command (the scenario's operations_script, the plant's services); the controller follows the plans of the drive (its program) instead of the built-in reference. false: the drive always on, no brake, the built-in reference; true or false
    operations: false
    # the azimuth axis' zero: the absolute azimuth (north through east, on the cable wrap) of its encoder angle 0, where it is at t = 0; a trajectory's absolute azimuths are taken relative to it (the altitude's zero is altitude_start_deg) [deg]; a finite number in [-540.0, 540.0]
    azimuth_start_deg: 0.0
plant:
  ros__parameters:
    # realtime: when the plant itself runs more than stall_threshold_periods late (its host stalled it), 'slip' moves its schedule by the stall (emulated time stands still while the emulator was frozen) or 'catch_up' runs the missed ticks at once with the commands it has; one of 'slip', 'catch_up'
    on_plant_stall: 'slip'
    # realtime, on_plant_stall 'slip': a tick this many periods late (or more) is a stall of the plant [samples]; an integer in [1, 1000]
    stall_threshold_periods: 2
    # realtime: with no valid command for this many samples the drive goes to its safe state (0 V) until commands return [samples]; an integer in [1, 100000]
    command_timeout_periods: 20
    # a command beyond factor * voltage_limit is refused as absurd (below it is clamped); a finite number in [1.0, 1000000.0]
    absurd_command_factor: 10.0
    # the plant saves its whole state here every checkpoint_every samples; if the file exists at start-up it resumes from it (a restarted plant node, see docs/robustness.md); '' off; a string
    checkpoint_file: ''
    # samples between two checkpoints (at most the 1000 commands of the controller's history that a resumed plant replays) [samples]; an integer in [1, 1000]
    checkpoint_every: 100
    # /clock is published every clock_every samples [samples]; an integer in [1, 100000]
    clock_every: 1
    # the run also waits for a message on /mount/start (the launcher sends it once its recorder has matched every writer, so it misses no sample); true or false
    start_gate: false
    # drive_mode 'current': the amplifier's current loop rate (its sample-and-hold, one period of computation delay); a multiple of rate_hz [Hz]; a finite number in [1000.0, 100000.0]
    current_loop_hz: 10000.0
    # current sensor offset (not known to the controllers) [A]; a finite number in [-100.0, 100.0]
    current_offset_a: 0.01
    # current sensor quantisation step (a 12-bit converter over +-25 A; 0: none) [A]; a finite number in [0.0, 100.0]
    current_resolution_a: 0.0122
    # encoder quantisation step (0: none) [arcsec]; a finite number in [0.0, 3600.0]
    encoder_resolution_arcsec: 0.0
    # RK4 integration sub-steps per sample; an integer in [1, 1000]
    substeps: 10
    # load position at t = 0 [arcsec]; a finite number in [-1300000.0, 1300000.0]
    initial_position_arcsec: 0.0
    # true inertia / nominal (model) inertia (robustness case); a finite number in [0.1, 10.0]
    mismatch_J: 1.0
    # true Kt / nominal, applied to Ke too (equal in SI for a DC motor; robustness case); a finite number in [0.1, 10.0]
    mismatch_Kt: 1.0
    # true resistance / nominal (robustness case); a finite number in [0.1, 10.0]
    mismatch_R: 1.0
    # structural mode of the load against the driven wheel (0: rigid; robustness case) [Hz]; a finite number in [0.0, 1000.0]
    structural_mode_hz: 0.0
    # share of J_load in the structural mode (with structural_mode_encoder 'load' most of it: 0.8, the tube and optics on the spring); a finite number in [0.01, 0.99]
    structural_mode_fraction: 0.3
    # the structural mode's encoder: 'wheel' on the driven wheel (the motor side of the spring); 'load' on the structure, which is then also the scored truth (what the telescope points); one of 'wheel', 'load'
    structural_mode_encoder: 'wheel'
    # damping ratio of the structural mode; a finite number in [0.0, 1.0]
    structural_mode_damping: 0.02
    # LuGre static (break-away) friction (load side), >= Fc [N*m]; a finite number in [0.0, 10000000.0]
    Fs: 400.0
    # LuGre bristle stiffness (load side) [N*m/rad]; a finite number in (0.0, 100000000000000.0]
    sigma0: 300000000.0
    # LuGre bristle damping (load side) [N*m*s/rad]; a finite number in [0.0, 1000000000000.0]
    sigma1: 2000000.0
    # wind torque on (Eqs. 1-2); true or false
    wind_enabled: true
    # Davenport constant part C_T*q*A*D (Eq. 1), load side [N*m]; a finite number in [-10000000.0, 10000000.0]
    wind_constant_torque: 200.0
    # time-varying part (Eq. 2): uniform random in +-amplitude (paper, Sec. 5) [N*m]; a finite number in [0.0, 10000000.0]
    wind_gust_amplitude: 300.0
    # the gust torque is redrawn every wind_hold_s [s]; a finite number in (0.0, 3600.0]
    wind_hold_s: 0.01
    # 'steps': independent uniform gusts in +-wind_gust_amplitude (paper, Sec. 5); 'von_karman': Gaussian gusts with von Karman's spectrum (corner wind_corner_hz, -5/3 above it), the same RMS (amplitude / sqrt(3)); one of 'steps', 'von_karman'
    wind_model: 'steps'
    # wind_model 'von_karman': the spectrum's corner V / (8.43 L): 10 m/s over the ~5 m of the opening and structure the gusts reach [Hz]; a finite number in (0.0, 1000.0]
    wind_corner_hz: 0.25
    # unmodeled dynamics Delta: motor cogging torque amplitude (motor shaft) [N*m]; a finite number in [0.0, 10000.0]
    cogging_amplitude: 0.05
    # cogging periods per motor revolution; an integer in [1, 10000]
    cogging_periods: 36
    # holding brake on the motor shaft: the torque it holds before it slips (N times it on the axis) [N*m]; a finite number in (0.0, 1000000.0]
    brake_holding_torque: 100.0
    # holding brake: its torque while slipping (the dynamic one, <= brake_holding_torque), motor shaft [N*m]; a finite number in [0.0, 1000000.0]
    brake_slip_torque: 80.0
    # holding brake: the torsional stiffness from the engaged brake to the axis (brake, motor shaft, friction-drive contact in series), load side [N*m/rad]; a finite number in (0.0, 100000000000000.0]
    brake_stiffness: 400000000.0
    # holding brake: the damping across that stiffness, load side [N*m*s/rad]; a finite number in [0.0, 1000000000000.0]
    brake_damping: 1100000.0
    # holding brake: its spring force's rise from the command to engage to full (linear) [s]; a finite number in [0.0, 10.0]
    brake_engage_s: 0.1
    # holding brake: its spring force's fall from the command to release to none (linear) [s]; a finite number in [0.0, 10.0]
    brake_release_s: 0.15
    # holding brake: the drift of the engaged brake and the friction drive under load (micro-slip), at the holding torque; proportional to the load [rad/s]; a finite number in [0.0, 1.0]
    brake_creep: 1.0e-07
    # negative limit switch: the drive is inhibited toward it in hardware; the axis angle theta (altitude: its altitude minus altitude_start_deg) [deg]; a finite number in [-720.0, 720.0]
    limit_switch_min_deg: -40.0
    # positive limit switch (see limit_switch_min_deg) [deg]; a finite number in [-720.0, 720.0]
    limit_switch_max_deg: 40.0
    # negative hard limit, beyond the switch: the plant cuts the power and engages the brake, latched until the axis is back inside [deg]; a finite number in [-720.0, 720.0]
    hard_limit_min_deg: -42.0
    # positive hard limit (see hard_limit_min_deg) [deg]; a finite number in [-720.0, 720.0]
    hard_limit_max_deg: 42.0
    # the share of voltage_limit the axis' derived limits keep from the feed-forward for the controller's correction (core/control/axis_limits.py); a finite number in (0.0, 0.9]
    slew_voltage_headroom: 0.1
    # v_max of the derived limits as a share of the top speed the drive holds against the worst load; a finite number in (0.0, 0.95]
    slew_speed_fraction: 0.5
    # the acceleration's rise time of the derived limits: j_max = a_max / this (Rubin's TMA: 0.25 s) [s]; a finite number in [0.001, 100.0]
    slew_jerk_time_s: 0.25
    # the axis is in position once |encoder - the program's reference| stays within this for in_position_hold_s (core/control/in_position.py) [arcsec]; a finite number in (0.0, 3600.0]
    in_position_tolerance_arcsec: 0.05
    # see in_position_tolerance_arcsec [s]; a finite number in [0.0, 100.0]
    in_position_hold_s: 0.5
    # the scenario's operations, run in sample time by the plant's supervisor: entries 'TIME COMMAND ...' separated by ';' (e.g. '0.5 enable; 1 slew star; 15 stop; 17 disable'; grammar: docs/operations.md); '' none; a string
    operations_script: ''
    # the client that holds control at the start ('script': the scenario's own script; '' nobody: the first take_control gets it); a string
    operations_holder: 'script'
    # realtime: a command submitted while sample k is the newest takes effect at sample k + this (sampled time and lockstep: k + 1) [samples]; an integer in [1, 1000]
    operations_lead_samples: 2
    # the script's target 'star': where the star's track is at t = 0 against the axis' start position (the track in joint angles is the start position + this + the track from t = 0) [deg]; a finite number in [-360.0, 360.0]
    operations_star_offset_deg: 0.0
    # lower soft limit: targets below are refused, the supervisor stops the axis before it whatever the controller commands; inside the limit switch (limit_switch_min_deg; beyond it only to exercise the hardware layers) [deg]; a finite number in [-400.0, 400.0]
    soft_limit_min_deg: -38.0
    # upper soft limit (see soft_limit_min_deg) [deg]; a finite number in [-400.0, 400.0]
    soft_limit_max_deg: 38.0
    # the supervisor's margin: it takes over when the stopping distance (and the lag of its own velocity loop against the full torque) comes within this of a soft limit [deg]; a finite number in [0.0, 10.0]
    soft_limit_margin_deg: 0.01
    # bandwidth of the supervisor's own velocity loop (quick stop, jog) on the encoder velocity [Hz]; a finite number in [0.1, 100.0]
    stop_bandwidth_hz: 5.0
    # the fastest jog (load side) [deg/s]; a finite number in (0.0, 10.0]
    jog_max_speed_deg_s: 0.1
    # the longest jog [s]; a finite number in (0.0, 100000.0]
    jog_max_duration_s: 600.0
    # the axis is at rest when the encoder's speed stays below this for at_rest_s (the brake then engages) [arcsec/s]; a finite number in (0.0, 1000000.0]
    at_rest_speed_arcsec_s: 10.0
    # see at_rest_speed_arcsec_s [s]; a finite number in [0.0, 100.0]
    at_rest_s: 0.1
observer:
  ros__parameters:
    # fault injection: each encoder sample is lost on its way to the observer with this probability (a step without correction); seeded, see docs/robustness.md; a finite number in [0.0, 0.9]
    encoder_drop_probability: 0.0
    # fault injection: extra transport delay of the encoder samples (corrected late, propagated to the present; whole samples in lockstep and offline) [s]; a finite number in [0.0, 1.0]
    encoder_extra_delay_s: 0.0
    # offline simulator fault: the observer is lost from this time (0 with observer_outage_s = 0: none); in the graph kill the node instead [s]; a finite number in [0.0, 1000000.0]
    observer_outage_start_s: 0.0
    # offline simulator fault: length of the observer outage; it restarts fresh after [s]; a finite number in [0.0, 1000000.0]
    observer_outage_s: 0.0
    # disturbance model: 'scaled' (noise-aware default: [1, v_hat/v_scale]), 'constant' ([1]) or 'paper' (Eq. 13 on measured states, raw SI); one of 'constant', 'scaled', 'paper'
    regressor: 'scaled'
    # 'nlms': normalised gradient; 'gradient': Eq. 20 law dtheta/dt = Gamma*(C xi)' e; one of 'nlms', 'gradient'
    adaptation: 'nlms'
    # nlms: step mu in (0, 2); gradient: Gamma (scalar times identity); a finite number in (0.0, 1e+30]
    adaptation_rate: 0.1
    # nlms: nu in mu*M^T e/(nu + |M|^2), in units of noise variance; a finite number in [0.0, 1e+30]
    adaptation_regularisation: 1.0
    # sigma-modification rate pulling theta_hat to 0 [1/s]; a finite number in [0.0, 10000.0]
    leakage: 0.01
    # projection: each theta_hat component kept in +-theta_bound [N*m]; a finite number in (0.0, 1000000000000.0]
    theta_bound: 100.0
    # v_scale of the 'scaled' regressor [rad/s]; a finite number in (0.0, 10.0]
    velocity_scale: 5.0e-05
    # Kalman design of the output-injection gain: white torque noise per sample (motor shaft), 1 sigma [N*m]; a finite number in (0.0, 1000000.0]
    process_noise: 3.0
    # drive_mode 'current': the Kalman filter's random walk on the disturbance d (motor shaft), its intensity; 25 is the default wind's: gusts of +-wind_gust_amplitude / gear_ratio redrawn every wind_hold_s change d by sqrt(2/3) * 3 N*m per 10 ms [N*m/sqrt(s)]; a finite number in (0.0, 1000000.0]
    kalman_disturbance_noise: 25.0
    # use the measured velocity as a second output (weighted by its noise); true or false
    use_velocity: true
controller:
  ros__parameters:
    # 'hosm' (Eq. 12 fed by the adaptive observer), 'hosm_true_accel' (HOSM fed the true acceleration: the observer's upper bound; the node reads /mount/truth), 'hosm_levant' (HOSM fed by Levant's differentiator on the encoder), 'pip' (PI-P cascade), 'pid', 'smc' (boundary-layer sliding mode); see core/control/factory.py; one of 'hosm', 'hosm_true_accel', 'hosm_levant', 'pip', 'pid', 'smc', 'cascade'
    controller: 'hosm'
    # gain preset of pip/pid/smc: 'robust' (phase margin >= 30 deg), 'aggressive' (grid optimum, < 10 deg) or, pip only, 'loop_shaped' (lamost-mount-design: sensitivity peak <= 2, robust to a sample of delay and to the mismatch, with reference feed-forward); one of 'robust', 'aggressive', 'loop_shaped'
    baseline_tuning: 'robust'
    # gain preset of controller 'cascade' (lamost-mount-design --set drive_mode=current --set controller=cascade): 'robust' (passes every rule: sensitivity peak, a sample of delay, the mismatch both ways, noise, start), 'aggressive' (the best simulated error; the rules it breaks: docs/cascade.md); one of 'robust', 'aggressive'
    cascade_tuning: 'robust'
    # 'levant': Eq. 12 (Levant 2003 nested sign); 'quasi_continuous': Levant 2005 (continuous away from the origin: about half the error when sampled); one of 'levant', 'quasi_continuous'
    hosm_law: 'levant'
    # a in Eq. 12: voltage magnitude, <= voltage_limit [V]; a finite number in (0.0, 10000.0]
    hosm_gain: 24.0
    # inner coefficient (1 in Eq. 12); a finite number in (0.0, 1000000.0]
    hosm_beta1: 1.0
    # outer coefficient (2 in Eq. 12); a finite number in (0.0, 1000000.0]
    hosm_beta2: 2.0
    # Levant differentiator constant L >= |s'''| [rad/s^3]; a finite number in (0.0, 1000000.0]
    levant_lipschitz: 12.0
    # s = theta - k(t) with theta from the 'observer' (filtered) or 'measured' encoder; one of 'observer', 'measured'
    position_source: 'observer'
    # law while the observer's estimate is stale: 'levant' (HOSM on Levant's differentiator of the encoder), 'pid' (robust PID on the encoder) or 'zero' (0 V); with drive_mode 'current' the cascade on the encoder's position and velocity, or 'zero' (0 N*m); see docs/robustness.md; one of 'levant', 'pid', 'zero'
    degraded_law: 'levant'
    # realtime: no estimate for this many encoder samples -> degraded law (lockstep: four re-sends of a sample by the plant) [samples]; an integer in [1, 100000]
    observer_timeout_periods: 5
    # the nominal law takes over again on a fresh estimate of this age (the observer's current estimate has run this many samples; offline: this many fresh in a row) [samples]; an integer in [1, 1000000]
    observer_recovery_periods: 500
    # 'sine' 10"sin t + 10", 'slope' 1"t + 1", 'tracking' constant-rate ramp, 'star' a star's track on axis (astropy, offline), 'trajectory' what a client sends on /mount/trajectory (docs/trajectory.md); one of 'sine', 'slope', 'tracking', 'star', 'trajectory'
    reference: 'sine'
    # sine reference amplitude [arcsec]; a finite number in [-1000000.0, 1000000.0]
    sine_amplitude_arcsec: 10.0
    # sine reference offset [arcsec]; a finite number in [-1300000.0, 1300000.0]
    sine_offset_arcsec: 10.0
    # sine reference angular frequency [rad/s]; a finite number in (0.0, 1000.0]
    sine_omega: 1.0
    # slope reference rate [arcsec/s]; a finite number in [-1000000.0, 1000000.0]
    slope_rate_arcsec_s: 1.0
    # slope reference offset [arcsec]; a finite number in [-1300000.0, 1300000.0]
    slope_offset_arcsec: 1.0
    # tracking ramp rate (sidereal: 15.041) [arcsec/s]; a finite number in [-1000000.0, 1000000.0]
    tracking_rate_arcsec_s: 15.041
    # tracking ramp offset [arcsec]; a finite number in [-1300000.0, 1300000.0]
    tracking_offset_arcsec: 0.0
    # HOSM's voltage plus the nominal model's inverse of the reference, Ke N k' + R (J_eq N k'' + load) / Kt + L J_eq N k''' / Kt (load: the viscous and Coulomb friction at k' and the altitude's unbalance): what a slew needs beyond the sign law's hosm_gain (core/operations/feedforward.py); true or false
    hosm_feedforward: false
    # reference 'star': a catalogue name (core/sky/catalogue.py), 'RA,DEC' (ICRS, deg) or 'zenith_pass' (a star culminating 1 deg from the zenith mid-run); a string
    star_target: 'Capella'
    # reference 'star': UTC instant of t = 0, ISO 8601; a string
    star_start_utc: '2026-12-16T13:00:00'
    # reference 'star': atmospheric refraction in the altitude (standard atmosphere); true or false
    star_refraction: false
    # reference 'star': astropy sample step, interpolated in between [s]; a finite number in [0.01, 60.0]
    star_step_s: 1.0
    # observing site: 'xinglong' (40.3958 N, 117.5775 E, 960 m), 'lenghu' (38.6068 N, 93.8961 E, 4200 m) or 'custom' (site_latitude_deg, ...); one of 'xinglong', 'lenghu', 'custom'
    site: 'xinglong'
    # site 'custom': geodetic latitude [deg]; a finite number in [-90.0, 90.0]
    site_latitude_deg: 40.3958
    # site 'custom': longitude, east positive [deg]; a finite number in [-180.0, 360.0]
    site_longitude_deg: 117.5775
    # site 'custom': height above the ellipsoid [m]; a finite number in [-500.0, 9000.0]
    site_height_m: 960.0
    # rate limit of either axis: a star track that needs more is refused [deg/s]; a finite number in (0.0, 100.0]
    mount_max_rate_deg_s: 1.0
    # acceleration limit of either axis: a star track that needs more is refused [deg/s^2]; a finite number in (0.0, 100.0]
    mount_max_accel_deg_s2: 0.5
    # highest altitude the mount points at: a star track that goes higher is refused [deg]; a finite number in [1.0, 90.0]
    mount_max_altitude_deg: 90.0
    # lowest altitude the mount points at: a star track that goes lower is refused [deg]; a finite number in [0.0, 89.0]
    mount_min_altitude_deg: 10.0
    # a trajectory point due sooner than this after the newest sample is ignored and counted (as Rubin's TMA ignores late track points) [s]; a finite number in [0.0, 10.0]
    track_min_advance_s: 0.005
    # the notice a client should give: points due sooner after the newest sample are counted (recommended 0.2-0.5 s) [s]; a finite number in [0.0, 60.0]
    track_send_ahead_s: 0.3
    # when the trajectory runs out the reference goes on at its last velocity for at most this long, then stops the axis under control [s]; a finite number in [0.0, 60.0]
    track_extrapolation_s: 1.0
    # a position jump of the reference where a new trajectory is spliced in, above which track_jump_policy 'refuse' refuses it [arcsec]; a finite number in [0.0, 3600000.0]
    track_jump_tolerance_arcsec: 5.0
    # a jump at the splice: 'blend' fades it out over track_blend_s (within the axis' limits, else refused), 'refuse' refuses a trajectory whose jump exceeds track_jump_tolerance_arcsec (a smaller one is faded); one of 'blend', 'refuse'
    track_jump_policy: 'blend'
    # the time a jump at the splice is faded over [s]; a finite number in (0.0, 60.0]
    track_blend_s: 0.5
    # a trajectory whose stamp is further than this from the graph time is refused (another clock: system time against graph time) [s]; a finite number in (0.0, 1000000000.0]
    track_clock_window_s: 86400.0
    # a trajectory may name only some of the axes (the others keep theirs); false: it must name every axis; true or false
    track_partial_joints: false
