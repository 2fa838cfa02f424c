# Configuration of the replication of Yu, Guo, Xu, Zhang, Lin (2024),
# "A cascaded control strategy for magneto-rheological dampers based on
# Hammerstein model", Mech. Syst. Signal Process., doi:10.1016/j.ymssp.2024.111748.
#
# Every key is validated against workflow/schemas/config.schema.yaml when the
# workflow loads; an unknown key, a wrong type or an out-of-range value stops
# the run before any job starts.  Units are in the key names or the comments.
# Choices the paper leaves open are listed in ERRATA.md with the key that
# controls them.

seed: 20240716            # base seed of every random draw (sensor noise, current programmes)

measured:
  # Real measurements of an MR damper (see resources/mr-damper-measured/README.md).
  # Files: four whitespace-separated columns (s, mm, mm/s, N), named
  # {amplitude}mm{frequency}Hz{current}A.txt with x for the decimal point.
  calibration_dir: resources/mr-damper-measured/calibration   # fitted by the calibration
  validation_dir: resources/mr-damper-measured/validation     # held out: only predicted
  pattern: "*.txt"                                             # file glob inside both folders

testbed:
  # Start values of the damper's modified Bouc-Wen model for the calibration,
  # which fits the parameters listed in calibration.parameters and keeps the
  # others: Spencer et al. (1997)'s published parameters, scaled to a 1.5 kN
  # damper.  The calibrated values are in results/testbed/calibrated_testbed.json.
  # SI units.
  damper:
    alpha_a: 23000.0       # Bouc-Wen stiffness at 0 A [N/m]
    alpha_b: 186000.0      # its current slope [N/(m A)]
    c0_a: 500.0            # post-yield damping at 0 A [N s/m]
    c0_b: 1700.0           # its current slope [N s/(m A)]
    c1_a: 28300.0          # pre-yield roll-off damping at 0 A [N s/m]
    c1_b: 3000.0           # its current slope [N s/(m A)]
    k0: 4690.0             # stiffness in series with c0 [N/m]
    k1: 500.0              # accumulator stiffness [N/m]
    f0: 0.0                # accumulator force at x = 0 (-k1 x0) [N]
    gamma: 3.63e+6         # Bouc-Wen shape [1/m^n]
    beta: 3.63e+6          # Bouc-Wen shape [1/m^n]
    A: 301.0               # Bouc-Wen scale [-] (kept fixed: A, alpha, gamma, beta are redundant)
    n: 2.0                 # Bouc-Wen exponent [-]
    i_sat: 2.0             # saturation current of alpha, c0, c1: p = p_a + p_b i_sat tanh(i/i_sat) [A]
  driver:
    time_constant_s: 0.005263  # commanded -> effective current lag [s] (Spencer's eta = 190 1/s)
  force_dynamics:
    # Second-order lag of the fluid and sensor chain.  Defaults: the paper's
    # identified G(s) = 579800 / (s^2 + 671.5 s + 579900), eq. (1).
    natural_frequency_rad_s: 761.51  # sqrt(579900) [rad/s]
    damping_ratio: 0.44090 # 671.5 / (2 sqrt(579900)) [-]
    dc_gain: 0.99983       # 579800 / 579900 [-]
  thermal:
    heat_capacity_J_K: 400.0  # damper body and fluid, about 0.8 kg of steel [J/K]
    thermal_resistance_K_W: 3.0  # natural convection from a small damper body [K/W]
    coil_resistance_ohm: 5.0  # at the reference temperature [ohm]
    coil_temp_coeff_1_K: 0.00393  # copper [1/K]
    ambient_C: 25.0        # room temperature [degC]
    reference_C: 25.0      # temperature at which the damper parameters hold [degC]
    yield_temp_coeff_1_K: 0.006  # yield term falls linearly by this per K [1/K]
    viscous_temp_coeff_1_K: 0.015  # viscous terms fall as exp(-k dT) [1/K]
    yield_floor: 0.05      # smallest yield factor [-]
  sensors:
    rate_Hz: 1000.0        # data-acquisition rate [Hz]
    force_noise_N: 5.0     # load-cell noise, standard deviation [N]
    force_offset_N: 3.0    # load-cell offset [N]
    encoder_resolution_m: 5.0e-5  # draw-wire encoder quantization step [m]
    velocity_cutoff_Hz: 50.0  # Butterworth low-pass on the differentiated displacement [Hz]
  integration:
    max_step_s: 2.0e-4     # largest internal Runge-Kutta step [s]
    max_travel_m: 5.0e-6   # largest piston travel per internal step [m]

calibration:
  # Damper parameters fitted by least squares on the free-run force of every file
  # in measured.calibration_dir (cost: sum over files of NRMSE^2).
  parameters: [alpha_a, alpha_b, c0_a, c0_b, c1_a, c1_b, k0, k1, f0, gamma, beta, i_sat]   # n is set per start
  bound_factor: 100.0        # positive parameters stay within [p0/f, p0*f] [-]
  max_duration_s: 20.0       # each measured record is cut to its first 20 s [s]
  max_nfev: 20               # largest number of cost evaluations of each local fit
  tolerance: 1.0e-6          # ftol and xtol of scipy.optimize.least_squares [-]
  starts:                    # multi-start: each entry overrides testbed.damper start values
    - {}                                               # Spencer's shape, n = 2
    - {n: 1.0, A: 30.0, gamma: 3000.0, beta: 3000.0}   # exponential approach to yield, n = 1

protocol:
  sine:
    # Section 2.1 / Table 1: sinusoidal strokes at constant currents, room temperature.
    frequencies_Hz: [0.16, 0.38, 0.80, 1.66]
    peak_speeds_m_s: [0.052, 0.131, 0.262, 0.524]  # Table 1's maximum piston speeds
    # null: amplitude of each test = peak speed / (2 pi f), about 52 mm, which
    # reproduces Table 1's speeds; a number [mm]: that amplitude for every test
    # (Table 1 prints 20 mm, which would give 0.020-0.209 m/s).  See ERRATA.md.
    amplitude_mm: null
    currents_A: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
    cycles: 3              # full-amplitude stroke cycles per test [-]
    ramp_cycles: 1.0       # amplitude ramp-in from rest before them [cycles]
  current_steps:
    # Excitation of the force dynamics for the linear-block identification:
    # random current steps while the piston moves at constant speed both ways.
    speeds_m_s: [0.052, 0.131, 0.262]
    amplitude_mm: 50.0     # constant-speed legs run from -50 to +50 mm [mm]
    reversal_s: 0.02       # duration of each (half-cosine) velocity reversal [s]
    duration_s: 6.0        # per test [s]
    levels_A: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
    hold_s: [0.02, 0.1]        # each level is held for a time drawn from this range [s]
  heating:
    # "1 A for 3 minutes" (Section 5(2)): a sinusoidal stroke at 1 A heats the
    # damper through the thermal model; the hot protocol starts at the
    # temperature reached.
    current_A: 1.0
    duration_s: 180.0
    frequency_Hz: 0.38
    peak_speed_m_s: 0.131
  conditions: [room, hot]      # data sets generated (room: ambient; hot: after heating)

characteristics:
  # Operating point of Fig. 2 and Remark 3 at which the calibrated testbed is reported.
  frequency_Hz: 0.38
  peak_speed_m_s: 0.131
  current_A: 1.0
  cycles: 3
  hot_reference_C: 125.0       # temperature of the literature force-drop comparison [degC]

figures:
  fig02_currents_A: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  fig02_frequency_Hz: 0.38
  fig05_currents_A: [0.2, 0.6, 1.0]   # Fig. 5: forward network against data, free run
  fig05_frequency_Hz: 0.38
  fig06_frequency_Hz: 0.38            # Fig. 6: modelling error without/with the previous-force input
  fig06_current_A: 1.0
  fig09_test: sine_f0.38Hz_i1.00A     # Fig. 9: the held-out segments of this test's stroke
  titles:                             # titles of the figures that carry one
    fig11: "y* = 2.5 sin(2π·5 t) kN"
    fig12: "y* = 1 − 2 sin(2 − cos(2π·0.5 t) − cos(2π·3 t)) kN"
    fig14: Damping force tracking at room temperature
    fig15: Damping force tracking at high temperature
    fig16: Seat suspension on continuous bumps at 10 km/h, high temperature
    fig17: Seat suspension on continuous bumps at 30 km/h, high temperature

identification:
  # Hammerstein model, Sections 2.2-3.1 (stage 2).
  data: room                 # data set the models are identified on (its sinusoidal tests)
  decimate: 2                # model rate = DAQ rate / decimate: 500 Hz (ERRATA.md, E14)
  training_kinds: [sine]     # tests the forward network is trained on: sine (the paper), optionally current_steps (E20)
  train_fraction: 0.75       # share of each contiguous block used for training (paper: 75 %)
  validation_fraction: 0.2   # share of each block's training part held out to early-stop and select models on;
                             # the test part (the other 25 %) is scored once (ERRATA.md, E32)
  split_blocks: 5            # contiguous blocks per test for the train/test split: not a divisor of the
                             # 4 stroke cycles (ramp + 3), so the test segments cover every phase (E15)
  withheld_frequency_Hz: 0.8 # out-of-distribution check: the forward network retrained without the tests at this
                             # stroke frequency, scored on them (one of protocol.sine.frequencies_Hz) [Hz]
  forward:
    n_hidden: 12             # hidden tanh neurons q (paper: 12)
    seed: 1                  # seed of the initial weights
    one_step:                # series-parallel LM (measured previous force), trainlm defaults
      max_epochs: 200
      max_fail: 6            # validation checks without improvement before stopping
    free_run_start: static   # start of the free-run LM: static (3-input network, zero feedback weight) or one_step
    free_run:                # output-error LM on the free-run residual (ERRATA.md, E15)
      max_epochs: 80
      max_fail: 1000000      # no early stop: the last epoch is kept; scored on the validation and test blocks
  hidden_study:              # the paper's trial of q = sqrt(m + g) + a (Section 2.2), same data and seed
    sizes: [3, 4, 5, 6, 7, 8, 9, 10, 11, 12]
    decimate: 5              # the trial runs at 200 Hz to bound its run time (E18)
    seeds: [1, 2, 3, 4, 5]   # the trial repeated over these initial-weight seeds: results/tables/hidden_layer_seeds.csv
    free_run:                # free-run LM budget of each trial (one-step settings as forward.one_step)
      max_epochs: 80
      max_fail: 1000000
  linear_block:              # G(s) from the current-step tests (ERRATA.md, E16)
    settle_s: 0.03           # settled: at least this long after a current command change [s]
    reversal_skip_s: 0.05    # each constant-speed leg is used from this long after its start [s]
    speed_fraction: 0.9      # constant-speed leg: |v| above this fraction of the median speed [-]
    degree: 3                # static map: polynomial degree in the coil current (plus a displacement term)
    orders: [1, 2, 3]        # ARX orders of the trial
  inverse:                   # inverse network (Section 3.1), trained on the forward network (ERRATA.md, E19)
    n_hidden: 12             # hidden tanh neurons
    seed: 2                  # seed of the initial weights
    profile_seed: 3          # seed of the random current profiles (training and test streams)
    levels_A: [0.0, 1.0]     # current range of the profiles, also the admissible (clipping) range [A]
    hold_s: [0.02, 0.1]      # each current level is held for a time drawn from this range [s]
    one_step:
      max_epochs: 200
      max_fail: 6
    free_run:                # free-run LM continued from the one-step network
      max_epochs: 100
      max_fail: 1000000
  measured:                  # the same forward network trained on the measured calibration files
    sample_time_s: 0.005     # every measured file is brought to 200 Hz (E14) by keeping every n-th sample [s]
  validation:                # Hammerstein validation (Section 2.3, Fig. 7)
    peak_speed_m_s: 0.131    # the tests at this peak piston speed, all currents [m/s]

identification_study:
  # Identification that holds where the controller uses it (ours, not the paper's; ERRATA.md E40-E42).  Not in
  # the default DAG: the targets results/tables/identification_study.csv and results/tables/model_structures.csv.
  protocol:                  # the informative protocol, on the testbed at room temperature (every stroke x programme)
    duration_s: 6.0          # each test [s]
    ramp_s: 0.5              # the sinusoidal and random strokes ramp in from rest over this [s]
    strokes:                 # piston strokes: sine (amplitude, frequency), constant_speed (amplitude, speed, reversal)
      lockup: {kind: sine, amplitude_mm: 1.0, frequency_Hz: 1.0}      # 6 mm/s peak: the piston nearly locked
      small: {kind: sine, amplitude_mm: 4.0, frequency_Hz: 2.0}       # 50 mm/s
      seat: {kind: sine, amplitude_mm: 12.0, frequency_Hz: 1.0}       # 75 mm/s, the seat's stroke
      large: {kind: sine, amplitude_mm: 40.0, frequency_Hz: 1.0}      # 0.25 m/s, as the Section 4 motion
      slow_legs: {kind: constant_speed, amplitude_mm: 5.0, speed_m_s: 0.01, reversal_s: 0.02}   # slow reversals
      fast_legs: {kind: constant_speed, amplitude_mm: 20.0, speed_m_s: 0.1, reversal_s: 0.02}
      random: {kind: random, rms_mm: 4.0, band_Hz: [0.3, 4.0]}       # band-limited random stroke, like a seat's
    currents:                # current programmes, each under every stroke
      steps: {kind: steps, range_A: [0.0, 1.0], hold_s: [0.01, 0.2]}               # random levels and holds
      multisine: {kind: multisine, range_A: [0.0, 1.0], band_Hz: [0.2, 25.0], lines: 30}  # within the driver's 30 Hz
  training_kinds: [sine, informative]   # the rich model: the paper's sinusoids and the informative tests
  structures:                # model structures beside the 4-12-1 network, each family selected on validation (E41)
    decimate: 5              # on the testbed the study runs at 200 Hz, as the hidden-layer trial (E18)
    seed: 1
    weighted: true           # each test's squared error weighted by its inverse mean square force (its NRMSE^2)
    one_step: {max_epochs: 200, max_fail: 6}     # the start without force feedback, one step ahead, early-stopped
    free_run: {max_epochs: 200, max_fail: 20}    # free-run LM, the best validation epoch kept
    narx: {exogenous_lags: [1, 2, 3], output_lags: [1, 2], n_hidden: [12]}     # input and force lags
    latent: {exogenous_lags: [1, 2], latent_states: [1], n_hidden: [12, 20]}   # a second fed-back state
    gru: {hidden: [16], window: 200, epochs: 1000, learning_rate: 0.02, check_every: 20}   # window [samples]

control:
  # The lower-level triple-step controller (Section 3.2; ERRATA.md, E21).
  gains: {k0: 3994.0, k1: 2496.0, k2: 2000.0}   # the paper's gains: k0 [1/s^2], k1 [1/s], k2 [1/s]
  law:
    form: corrected          # expansion of (23): corrected, or printed (the paper's (24), unstable)
    output_gain: corrected   # divide the output gain c out of (9) and (23): corrected, or printed
  rate_Hz: 10000.0           # control rate; the corrected poles near 2000-2500 rad/s need > ~2 kHz [Hz]
  rate_study:                # the sampled law on the linear block at several rates
    rates_Hz: [1000.0, 2000.0, 5000.0, 10000.0]
    reference_amplitude_N: 2500.0
    reference_frequency_Hz: 5.0
    duration_s: 1.0
    settle_s: 0.4            # the error is measured after this time [s]
  lower_levels:              # settings of the baseline lower levels beside the paper's two (ERRATA.md, E33)
    heaviside: {}            # clipped-optimal law (Dyke et al. 1996): no settings beyond the current range
    inverse_pi:              # the inverse model with PI feedback on the measured force
      driver_time_constant_s: 0.005263  # the current driver's lag of the design plant G(s)/(tau s + 1) [s]
      crossover_plant_phase_deg: -45.0  # the PI loop crosses over where the design plant's phase is this [deg]
      phase_margin_deg: 60.0            # with this phase margin [deg]
    cascade_1kHz:            # the cascade at the DAQ rate, gains mapped to keep the paper's z-plane poles (E36)
      rate_Hz: 1000.0        # its control and current-update rate [Hz]

simulation:
  # Section 4: force tracking on the identified Hammerstein model (ERRATA.md, E22-E24).
  network_update: delay_line   # networks at every control step, memory inputs one model period back; or hold (E22)
  band_limit: true             # clip the inverse network's input to the force band the damper can reach (E22)
  observer_pole_factor: 2.0    # observer poles = this x the law's two fast error poles [-]
  current_range_A: [0.0, 1.0]  # admissible coil current [A]
  percent_base_N: 2500.0       # Table 2's percentage = max error / this (the paper's 2.5 kN amplitude) [N] (E24)
  noise_N: 5.0                 # force-sensor noise of the noisy variant, standard deviation [N] (the testbed's)
  record_every: 5              # the five-frequency time series and every recording keep every n-th sample [-]
  motion:                      # piston motion that makes the references achievable (E23)
    peak_speed_m_s: 0.262      # speed at the largest positive reference: a Table 1 speed; 1 A reaches ~2.9 kN [m/s]
    max_stroke_m: 0.05         # the motion is scaled down to stay within the trained stroke (~52 mm) [m]
    leads_ms: [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]   # candidate velocity leads [ms]
  references:                  # Table 2's signals: kind, parameters, run length and start of the measures [s]
    fig11: {kind: sine, amplitude_N: 2500.0, frequency_Hz: 5.0, duration_s: 2.0, settle_s: 1.0}
    fig12: {kind: composite, offset_N: 1000.0, amplitude_N: 2000.0, frequencies_Hz: [0.5, 3.0], duration_s: 4.0,
            settle_s: 2.0}
  five_frequency:              # the sinusoidal reference at several frequencies, cascade against OLC-IM
    frequencies_Hz: [0.5, 1.0, 2.5, 5.0, 10.0]
    amplitude_N: 2500.0
    cycles: 4                  # run length [cycles]
    settle_cycles: 2           # the measures start after this many cycles [cycles]

seat:
  # Section 5: the seat-suspension experiments on the virtual testbed (ERRATA.md, E26-E29).
  rig:                       # seat plus occupant on a spring, the MR damper beside it
    mass_kg: 80.0            # typical seat + occupant share (single-DOF seat models: 60-100 kg) [kg]
    natural_frequency_Hz: 2.0  # typical suspended-seat natural frequency (1.5-2.5 Hz) [Hz]
    parasitic_damping_Ns_m: 50.0  # friction-like damping of the seat mechanism [N s/m]
  base_motion: vehicle       # vehicle: road -> quarter vehicle -> cab floor; direct: the road moves the base (E26)
  vehicle:                   # quarter vehicle under the cab (a passenger-car quarter: body mode ~1.05 Hz)
    body_mass_kg: 400.0
    wheel_mass_kg: 40.0
    suspension_stiffness_N_m: 19107.0   # 400 kg (2 pi 1.1 Hz)^2 [N/m]
    suspension_damping_Ns_m: 1659.0     # 30 % of critical on the body [N s/m]
    tyre_stiffness_N_m: 160000.0
  smc:                       # upper level, barrier-function adaptive sliding mode (Obeid et al. 2018)
    gains: {lam: 3.14, eps: 0.3, kbar: 50.0}   # sigma = v_s + lam x_s [1/s]; band eps [m/s]; adaptation [1/s^2]
    f_max_N: 1500.0          # Remark 3: desired force within +-1500 N [N]
    surface: absolute        # the seat's absolute motion (skyhook-like), or relative
    switching: sign
  sensors: measured          # the models see the DAQ's signals (measured) or the true piston motion (ideal) (E26)
  project_desired: true      # the desired force is limited to the force band the models give the damper (E28)
  demand_definition: shaped  # the headline error of Tables 3-6: against the raw, the projected or the shaped demand (E30)
  passive:                   # the passive baselines, read off a sweep by criteria fixed before the run (E29)
    sweep_currents_A: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
    fixed_criterion: room_mean_wk_rms   # the fixed setting: lowest mean Wk-weighted RMS over the roads, room temperature
  reference_filter_Hz: 100.0 # state-variable filter giving the triple-step law y*' and y*'' (E27) [Hz]
  desired_lag_s: 0.005263    # first-order shaping of the desired force to the current driver's lag; 0: none (E30) [s]
  record_every: 10           # time series and recordings keep every n-th control step (1 kHz) [-]
  roads:                     # name -> road; settle_s: the measures start here [s]
    sine: {kind: sine, frequency_Hz: 2.5, amplitude_m: 0.05, ramp_s: 0.5, duration_s: 6.0, settle_s: 1.0}
    random: {kind: iso8608, speed_m_s: 20.0, gd_n0_m3: 2.56e-4, duration_s: 10.0, settle_s: 1.0}  # class C
    bump10: {kind: bumps, speed_km_h: 10.0, heights_m: [0.04, 0.06], length_m: 1.0, spacing_m: 10.0, start_m: 5.0,
             duration_s: 7.0, settle_s: 0.0}
    bump30: {kind: bumps, speed_km_h: 30.0, heights_m: [0.04, 0.06], length_m: 1.0, spacing_m: 10.0, start_m: 5.0,
             duration_s: 3.0, settle_s: 0.0}
  table_roads: [sine, random]   # the roads of Tables 3-6
  fig16_road: bump10            # Fig. 16: bumps at 10 km/h, hot
  fig17_road: bump30            # Fig. 17: bumps at 30 km/h, hot
  temperature_sweep:
    road: random
    steps: 6                 # temperatures from ambient to the hot state, evenly spaced [-]

monte_carlo:
  # Every Section 4 simulation and seat experiment repeated over seeds (ERRATA.md, E35).
  seeds: 20                  # number of seeds N [-]
  seeds_per_shard: 20        # seeds per shard job [-] (a cluster runs the shards in parallel)
  batch_runs: 32             # rig runs per batched call (memory: about 6.4 MB per run of 10 s) [-]
  parameter_inflation: autocorrelation  # calibration covariance inflated for the residuals' autocorrelation; none
  confidence: 0.95           # of the Wilson interval of a claim's share of seeds [-]

recordings:
  # The unit of every column a recording may plot or show (column -> unit).  A numeric column of a recorded
  # file that is not named here stops its record_* rule: a unit is never guessed, and a view never mixes two.
  units:
    force_N: N
    force_true_N: N
    force_damper_N: N
    force_meas_N: N
    force_ref_N: N
    force_desired_N: N
    force_smc_N: N
    desired_N: N
    one_step_N: N
    free_run_N: N
    static_N: N
    hammerstein_N: N
    band_low_N: N
    band_high_N: N
    force_projected_N: N
    band_low_current_N: N
    band_high_current_N: N
    error_N: N
    u0_N: N
    u1_N: N
    u2_N: N
    u_N: N
    static_force_N: N
    x1_hat_Ns2: "N·s²"
    x2_hat_Ns: "N·s"
    displacement_m: m
    displacement_true_m: m
    road_m: m
    base_displacement_m: m
    seat_displacement_m: m
    stroke_m: m
    displacement_meas_m: m
    amplitude_m: m
    velocity_m_s: m/s
    velocity_true_m_s: m/s
    base_velocity_m_s: m/s
    seat_velocity_m_s: m/s
    piston_velocity_m_s: m/s
    velocity_meas_m_s: m/s
    sigma_m_s: m/s
    seat_acceleration_m_s2: "m/s²"
    smc_gain_m_s2: "m/s²"
    current_A: A
    current_cmd_A: A
    current_eff_A: A
    current_true_A: A
    current_level_A: A
    temperature_C: "°C"
    frequency_Hz: Hz
  # Test conditions: a listed column that is constant within every test of a file is shown as text in the
  # test's tab instead of being plotted (a listed column that varies, e.g. the inverse model's current_A, is a
  # channel like any other).
  conditions: [condition, kind, frequency_Hz, amplitude_m, current_level_A, current_A]
  # The views of each kind of recording, in order: title -> channels, one unit per view (the unit is added to
  # the title).  Each scenario tab holds these views with every run of the scenario; a channel of a file that
  # no view names gets a view of its own, hidden at first.  See docs/recording.md.
  views:                     # the data sets (room, hot, heating)
    Force: [force_N, force_true_N, force_damper_N]
    Displacement: [displacement_m, displacement_true_m]
    Velocity: [velocity_m_s, velocity_true_m_s]
    Current: [current_cmd_A, current_eff_A]
    Temperature: [temperature_C]
  identification_views:      # the models against the data (forward, ablation, hammerstein, inverse)
    Force: [force_N, desired_N, one_step_N, free_run_N, static_N, hammerstein_N]
    Current: [current_A, current_true_A]
    Displacement: [displacement_m]
    Velocity: [velocity_m_s]
  simulation_views:          # the Section 4 simulations (Figs. 11-12, the five-frequency study)
    Force: [force_N, force_ref_N, band_low_N, band_high_N]
    Tracking error: [error_N]
    Current: [current_A]
    Control force u: [u_N]
    Piston displacement: [displacement_m]
    Piston velocity: [velocity_m_s]
  seat_views:                # the seat experiments (Section 5)
    Seat and road displacement: [seat_displacement_m, road_m, base_displacement_m]
    Seat acceleration: [seat_acceleration_m_s2]
    Force: [force_N, force_desired_N, force_projected_N, band_low_current_N, band_high_current_N]
    Current: [current_eff_A, current_cmd_A]
    Stroke: [stroke_m, displacement_meas_m]            # the true stroke and the encoder's
    Piston velocity: [piston_velocity_m_s, velocity_meas_m_s]  # the true velocity and the DAQ's filtered one
    Temperature: [temperature_C]
