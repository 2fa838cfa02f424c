# Reduced configuration for the test suite: the whole DAG in well under two
# minutes.  Merged over config/config.yaml (only the keys below change).
measured:
  pattern: "*Hz[01]A.txt"     # the 0 A and 1 A files only (8 calibration files, 2 validation files)
calibration:
  max_duration_s: 4.0
  max_nfev: 2
protocol:
  sine:
    frequencies_Hz: [0.38, 1.66]
    peak_speeds_m_s: [0.131, 0.524]
    currents_A: [0.0, 0.5, 1.0]
    cycles: 1.5
  current_steps:
    speeds_m_s: [0.131]
    duration_s: 1.5
  heating:
    duration_s: 20.0
identification:
  decimate: 5                 # networks at 200 Hz: a quarter of the default's training time
  withheld_frequency_Hz: 1.66 # 0.8 Hz is not generated here
  forward:
    one_step:
      max_epochs: 30
    free_run:
      max_epochs: 3
  inverse:
    one_step:
      max_epochs: 30
    free_run:
      max_epochs: 3
  hidden_study:
    sizes: [3, 12]
    seeds: [1, 2]             # two seeds: results/tables/hidden_layer_seeds.csv still gathers more than one
    free_run:
      max_epochs: 2
characteristics:
  cycles: 1
figures:
  fig02_currents_A: [0.0, 0.5, 1.0]
  fig05_currents_A: [0.5, 1.0]
simulation:
  motion:
    leads_ms: [0.0, 4.0, 8.0]
  five_frequency:
    frequencies_Hz: [2.5, 10.0]
seat:
  roads:
    sine: {duration_s: 3.0}
    random: {duration_s: 3.0}
    bump10: {spacing_m: 5.0, duration_s: 4.5}
    bump30: {duration_s: 2.5}
  temperature_sweep:
    steps: 3
  passive:
    sweep_currents_A: [0.0, 0.3, 1.0]
monte_carlo:
  seeds: 3                    # two shards: the gather reads more than one
  seeds_per_shard: 2
identification_study:
  # The study targets (not in the default DAG) on a small scale: every stroke and current programme kept
  # (the evaluation sets need the small strokes), shorter tests, few epochs, two candidates in each lag grid
  # so that the selection on validation has a choice, a tiny GRU.
  protocol:
    duration_s: 2.0
    ramp_s: 0.25
  structures:
    one_step: {max_epochs: 10, max_fail: 6}
    free_run: {max_epochs: 2, max_fail: 20}
    narx: {exogenous_lags: [1, 2], output_lags: [1], n_hidden: [4]}
    latent: {exogenous_lags: [1], latent_states: [1], n_hidden: [3, 4]}
    gru: {hidden: [4], window: 40, epochs: 10, check_every: 5}
