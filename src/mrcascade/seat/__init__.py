"""The seat-suspension experiments of Section 5: the rig, its closed loop on the virtual testbed, the
experiments and their tables."""
