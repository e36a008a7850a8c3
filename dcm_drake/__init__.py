"""dcm_drake: 3-D bipedal walking control based on the Divergent Component of Motion.

Englsberger, Ott, Albu-Schaeffer, "Three-Dimensional Bipedal Walking Control Based on
Divergent Component of Motion", IEEE T-RO 31(2), 2015. Equation numbers in docstrings
refer to that paper.

``dcm_drake.core`` is the pure numerical core (numpy only, no Drake types);
``dcm_drake.systems`` holds the Drake ``LeafSystem`` shells around it.
"""

__version__ = "0.1.0"
