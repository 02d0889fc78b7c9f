"""Contact mechanics of the paper: materials, Hertz, contact laws, overlaps, stiffness,
preload, scaling, stability and deflection -- pure functions on numpy arrays."""
