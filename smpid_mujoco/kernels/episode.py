"""The Gymnasium environment's per-step arithmetic: the action's clipping and scaling, and the reward.

envs/trms.py's docstring defines both; TRMSEnv and the vector environment over lanes (envs/lanes.py) call
these functions (the lanes compiled).
"""

from __future__ import annotations

import math


def voltages(a_tail, a_main, tail_limit, main_limit):
    """The action (fractions of the motor limits, clipped to [-1, 1]) as voltages: (a_tail, a_main,
    u_tail, u_main)."""
    a_tail = min(1.0, max(-1.0, a_tail))
    a_main = min(1.0, max(-1.0, a_main))
    return a_tail, a_main, a_tail * tail_limit, a_main * main_limit


def reward(w_yaw, w_pitch, w_effort, e_yaw, e_pitch, a_tail, a_main):
    """-(w_yaw e_yaw^2 + w_pitch e_pitch^2 + w_effort |a|^2); -1e6 where that is not a number (a state
    that left every bound: as bad as it gets, and still a number)."""
    r = -(w_yaw * e_yaw * e_yaw + w_pitch * e_pitch * e_pitch + w_effort * (a_tail * a_tail + a_main * a_main))
    return r if math.isfinite(r) else -1e6
