# The reduced Monte Carlo of the SLURM test (tests/test_slurm.py): 2 seeds in 2 shard jobs, merged over
# config/config.yaml on top of a finished full replication.
monte_carlo:
  seeds: 2
  seeds_per_shard: 1
