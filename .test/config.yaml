# Reduced configuration for the test suite: the whole DAG in well under two
# minutes.  Merged over config/config.yaml (only the keys below change).
measured:
  pattern: "*1A.txt"          # the 1 A files only (4 calibration files, 1 validation file)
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
  forward:
    free_run:
      max_epochs: 3
characteristics:
  cycles: 1
figures:
  fig02_currents_A: [0.0, 0.5, 1.0]
  fig05_currents_A: [0.5, 1.0]
