"""Force-tracking control of the MR damper: the triple-step law of Section 3.2."""
