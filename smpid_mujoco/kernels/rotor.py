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


def settled_speed(drive, loss, forward, reverse, u):
    """The speed a DC-motor-driven rotor settles at under a held voltage u.

    drive*u = loss*w + k*w|w| with k = forward (w >= 0) or reverse: the root of the quadratic written
    without cancellation, 2a / (loss + sqrt(loss^2 + 4 k a)), a = |drive*u|. Both identified models'
    motors have this steady state."""
    target = drive * u
    a = abs(target)
    if a == 0.0:
        return 0.0
    k = forward if target > 0.0 else reverse
    return math.copysign(2.0 * a / (loss + math.sqrt(loss * loss + 4.0 * k * a)), target)
