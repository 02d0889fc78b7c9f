"""fixstiff -- stiffness, stability and deflection of fixtures and grasps.

Implements Lin, Burdick and Rimon, "Computation and Analysis of Natural Compliance in
Fixturing and Grasping Arrangements" (IEEE T-RO 2004).
"""

__version__ = "0.1.0"
