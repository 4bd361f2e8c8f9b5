"""The standard model's rotor moment curves and their inverse (docs/trms-model.md, M1 and M2):

    M = a tau |tau| + b tau            odd and strictly increasing, so it has a unique inverse
    tau = 2 M / (b + sqrt(b^2 + 4 a |M|))

The inverse solves a |tau|^2 + b |tau| = |M| with the root rationalised: no cancellation for small M, and
M / b when a = 0.
"""

from __future__ import annotations

import math


def moment_curve(tau, a, b):
    """M = a*tau*|tau| + b*tau."""
    return (a * abs(tau) + b) * tau


def inverse_moment_curve(moment, a, b):
    """The tau that gives ``moment`` on M = a*tau*|tau| + b*tau."""
    return 2.0 * moment / (b + math.sqrt(b * b + 4.0 * a * abs(moment)))
