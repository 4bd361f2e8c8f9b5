"""Fault injection: break one line at a time in the modules that produce reported numbers; the suite must fail.

Each mutant is a one-line change of the kind a reviewer fears — a flipped sign, a
dropped dt, a scaled term, an off-by-one — in a module whose output the project
reports. For each, this copies the repository to a temporary folder, applies the
change there (the working tree is never touched), runs the tests most likely to
catch it and, if they stay green, the whole suite, and records the first failing
test. A mutant that survives the whole suite is a hole in the tests.

    .venv/bin/python scripts/mutants.py            # every mutant (about 10 minutes)
    .venv/bin/python scripts/mutants.py summary    # those whose file or name contains 'summary'

docs/testing.md lists the result: the faults tried and the test that catches each.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
M = "smpid_mujoco/"

# (file, line as written, line broken, what the break means, tests tried first)
MUTANTS = [
    (
        M + "campaign/tune.py",
        'return min(evaluations, key=lambda e: e["objective"])["values"]',
        'return min(evaluations, key=lambda e: -e["success"])["values"]',
        "tune: the best by success alone, no cost tie-break",
        "test_tune",
    ),
    (
        M + "campaign/report.py",
        "settling = np.where(np.isnan(settling), math.inf, settling)",
        "settling = np.where(np.isnan(settling), 0.0, settling)",
        "campaign: runs that never settle counted as settled at 0 s",
        "test_campaign",
    ),
    (
        M + "fit/solve.py",
        "converged = bool(fit.by_tolerance and (",
        "converged = bool(fit.by_tolerance or (",
        "fit: converged with either half of its rule",
        "test_fit",
    ),
    (
        M + "kernels/episode.py",
        "w_pitch * e_pitch * e_pitch",
        "w_yaw * e_pitch * e_pitch",
        "environment: the pitch error weighted by the yaw weight",
        "test_envs",
    ),
    (
        M + "fit/__init__.py",
        "        result = polish(problem, result)",
        "        result = result",
        "fit: on sgn data the smooth surrogate's optimum, not polished",
        "test_fit",
    ),
    (
        M + "envs/__init__.py",
        "e.command(out[2], out[3], (out[0], out[1]))",
        "e.command(0.0, 0.0, (out[0], out[1]))",
        "environment: the policy's observer advanced without its commanded accelerations",
        "test_envs",
    ),
    (
        M + "kernels/reference.py",
        "speed = min(speed, braking_speed(max_accel, h, abs(e)))",
        "speed = min(speed, math.sqrt(0.25 * (max_accel * h) ** 2 + 2.0 * max_accel * abs(e)) - 0.5 * max_accel * h)",
        "reference: the braking bound of a continuous move (it passes the target)",
        "test_reference",
    ),
    (
        M + "summary.py",
        "band = 0.02 * step",
        "band = 0.2 * step",
        "settling band 20 % for 2 %",
        "test_metrics",
    ),
    (
        M + "summary.py",
        '"iae": float(np.sum(np.abs(e)) * dt)',
        '"iae": float(np.sum(np.abs(e)))',
        "IAE without dt",
        "test_metrics",
    ),
    (
        M + "summary.py",
        '"ise": float(np.sum(e * e) * dt)',
        '"ise": float(np.sum(np.abs(e)) * dt)',
        "ISE of |e|",
        "test_metrics",
    ),
    (
        M + "summary.py",
        "* direction))) / step * 100.0",
        "))) / step * 100.0",
        "overshoot ignores the direction",
        "test_metrics",
    ),
    (
        M + "summary.py",
        "duration = len(t) * dt",
        "duration = len(t)",
        "chattering per sample, not per second",
        "test_metrics",
    ),
    (
        M + "summary.py",
        '"rms_control": float(np.sqrt(np.mean(u * u)))',
        '"rms_control": float(np.mean(np.abs(u)))',
        "mean |u| for RMS",
        "test_metrics",
    ),
    (
        M + "summary.py",
        "settling = float(t[outside[-1] + 1])",
        "settling = float(t[outside[-1]])",
        "settling one sample early",
        "test_metrics",
    ),
    (
        M + "kernels/law.py",
        "s = e2 + 2.0 * lam * e1 + c[LAM2] * E",
        "s = e2 + lam * e1 + c[LAM2] * E",
        "sliding variable with lam for 2 lam",
        "test_controller",
    ),
    (
        M + "control/controller.py",
        'sign=1.0 if c.update_sign == "lyapunov" else -1.0',
        'sign=-1.0 if c.update_sign == "lyapunov" else 1.0',
        "the printed adaptation sign as default",
        "test_lyapunov",
    ),
    (
        M + "kernels/law.py",
        "kp += dt * c[GP] * (se * e1 - sigma * (kp - c[KP0]))",
        "kp += dt * c[GP] * (se * e1 + sigma * (kp - c[KP0]))",
        "sigma-modification pushes away",
        "test_models_and_options",
    ),
    (
        M + "kernels/law.py",
        "kp += dt * c[GP] * se * e1",
        "kp += c[GP] * se * e1",
        "kp adaptation without dt",
        "test_controller",
    ),
    (
        M + "kernels/law.py",
        "ki = min(max(ki, c[ILO]), c[IHI])\n    return kp, kd, ki, E + dt * e1, ri",
        "ki = min(max(ki, c[ILO]), c[IHI])\n    return kp, kd, ki, E + e1, ri",
        "E integrated without dt",
        "test_controller",
    ),
    (
        M + "kernels/law.py",
        "switch = s / ph if -ph < s < ph",
        "switch = s * ph if -ph < s < ph",
        "boundary layer s*phi for s/phi",
        "test_models_and_options",
    ),
    (
        M + "kernels/law.py",
        "se = c[SIGN] * s if abs(s) >= c[DZ] else 0.0",
        "se = c[SIGN] * s",
        "dead zone ignored",
        "test_controller",
    ),
    (
        M + "kernels/law.py",
        "kd = min(max(kd, c[DLO]), c[DHI])",
        "kd = max(kd, c[DLO])",
        "projection without the upper bound",
        "test_controller",
    ),
    (
        M + "control/controller.py",
        "kd=3.0 * w - config.pid_plant_damping",
        "kd=3.0 * w + config.pid_plant_damping",
        "PID tuned for -a",
        "test_models_and_options",
    ),
    (
        M + "kernels/law.py",
        "if saturated and c[FREEZE] != 0.0:",
        "if False:",
        "PID anti-windup ignored",
        "test_models_and_options",
    ),
    (
        M + "kernels/law.py",
        "lm = c[MP] * abs(xd1) + c[MD] * abs(xd2) + c[MI] * abs(ri)",
        "lm = c[MP] * abs(xd1) + c[MD] * abs(xd2)",
        "eq. (23) without its integral term",
        "test_controller",
    ),
    (
        M + "kernels/actuation.py",
        "m_pitch = m_pitch + gravity_moment(Mg, pitch)",
        "m_pitch = m_pitch - gravity_moment(Mg, pitch)",
        "gravity feed-forward with the wrong sign",
        "test_models_and_options",
    ),
    (
        M + "control/actuation.py",
        "return tau / h * (1.0 - decay)",
        "return 1.0",
        "cross-reaction feed-forward: MR at the step's start, not its mean",
        "test_models_and_options",
    ),
    (
        M + "kernels/actuation.py",
        "        m_yaw += cross_mean(kc, T0, Tp, cr_motor_mean, cr_lag_mean, c, d, a, cr_lag)\n",
        "        m_yaw -= cross_mean(kc, T0, Tp, cr_motor_mean, cr_lag_mean, c, d, a, cr_lag)\n",
        "cross-reaction feed-forward with the wrong sign",
        "test_models_and_options",
    ),
    (
        M + "kernels/actuation.py",
        "    return B1 * rate + B2 * coulomb(0, 1.0, rate)\n",
        "    return B1 * rate - B2 * coulomb(0, 1.0, rate)\n",
        "friction feed-forward's Coulomb term with the wrong sign",
        "test_controller_model",
    ),
    (
        M + "kernels/actuation.py",
        "        m_pitch = m_pitch + friction * friction_moment(B1_pitch, B2_pitch, rate_pitch)\n",
        "        m_pitch = m_pitch + friction * friction_moment(B1_pitch, B2_pitch, rate_yaw)\n",
        "pitch's friction feed-forward at the yaw reference's rate",
        "test_controller_model",
    ),
    (
        M + "kernels/actuation.py",
        "u = (tau + lag / tc * (tau_wanted - tau)) / gain if tc > 0.0 else tau_wanted / gain",
        "u = (tau + tc / lag * (tau_wanted - tau)) / gain if tc > 0.0 else tau_wanted / gain",
        "motor-lag compensation T/Tc inverted",
        "test_paper_results",
    ),
    (
        M + "kernels/actuation.py",
        "    return target + (tau - target) * decay\n",
        "    return target\n",
        "motor model without its lag",
        "test_models_and_options",
    ),
    (
        M + "kernels/rotor.py",
        "return 2.0 * moment / (b + math.sqrt(b * b + 4.0 * a * abs(moment)))",
        "return moment / (b + math.sqrt(b * b + 4.0 * a * abs(moment)))",
        "inverse moment curve off by 2",
        "test_rotor",
    ),
    (
        M + "rotor.py",
        "tau2 = tail_rotor_for_moment(p, p.kc * tau1)",
        "tau2 = tail_rotor_for_moment(p, -p.kc * tau1)",
        "trim against the wrong cross-reaction sign",
        "test_rotor",
    ),
    (
        M + "kernels/standard.py",
        "- kg * m1 * dw * math.cos(q)",
        "+ kg * m1 * dw * math.cos(q)",
        "gyroscopic term sign",
        "test_mujoco_vs_analytic",
    ),
    (
        M + "kernels/standard.py",
        "(-cr + kc * r1 + kc * T0 * dr1) / Tp",
        "(-cr + kc * r1 + kc * dr1) / Tp",
        "cross-reaction lead without T0",
        "test_analytic_plant",
    ),
    (
        M + "kernels/standard.py",
        "x[6] + kc * T0 / Tp * (tau1 - x[4])",
        "x[6] + 0.0 * (tau1 - x[4])",
        "torque mode drops the lead term's jump",
        "test_analytic_plant",
    ),
    (
        M + "kernels/standard.py",
        "return math.tanh(v / vs)",
        "return math.tanh(v * vs)",
        "smooth friction scale inverted",
        "test_analytic_plant",
    ),
    (
        M + "kernels/mujoco_inputs.py",
        "f_yaw = -B2_yaw * math.tanh(yaw_rate / vs) + d_yaw",
        "f_yaw = B2_yaw * math.tanh(yaw_rate / vs) + d_yaw",
        "MuJoCo smooth friction sign",
        "test_models_and_options",
    ),
    (
        M + "plants/mujoco_plant.py",
        "            self._d_yaw, self._d_pitch, 0.5 * dt,\n",
        "            self._d_yaw, self._d_pitch, 0.0,\n",
        "gyroscopic moment at the step's start",
        "test_mujoco_vs_analytic",
    ),
    (
        M + "kernels/mujoco_inputs.py",
        "+ 4.0 * (a * abs(th) + b) * th +",
        "+ 2.0 * (a * abs(th) + b) * th +",
        "Simpson weight 2 for 4",
        "test_mujoco_vs_analytic",
    ),
    (
        M + "plants/rigid.py",
        "q_psi += 0.5 * dm11 * dphi * dphi",
        "q_psi += dm11 * dphi * dphi",
        "centrifugal term doubled",
        "test_compare",
    ),
    (
        M + "plants/second_order.py",
        "ga * math.sin(gw * t + y1) + kp * y1 + kd * y2 + ki * yi",
        "ga * math.sin(gw * t + y1) + kp * y1 + kd * y2 - ki * yi",
        "paper plant's ki sign",
        "test_second_order_plant",
    ),
    (
        M + "kernels/reference.py",
        "w * w * (x1 - 2.0 * x2 + x3)",
        "w * (x1 - 2.0 * x2 + x3)",
        "prefilter's second derivative one w short",
        "test_reference",
    ),
    (
        M + "model.py",
        "beam.ipos = [0.0, 0.0, -d]",
        "beam.ipos = [0.0, 0.0, d]",
        "centre of mass above the pivot",
        "test_mujoco_model",
    ),
    (
        M + "compare.py",
        '"rms": float(np.sqrt(np.mean(d * d)))',
        '"rms": float(np.mean(np.abs(d)))',
        "comparison RMS as mean |d|",
        "test_compare",
    ),
    (
        M + "kernels/rotondo2013.py",
        "+ K[G] * (K[KA_KB] * c - K[KC] * s)",
        "+ K[G] * (K[KA_KB] * c + K[KC] * s)",
        "rotondo2013: gravity's sine term sign",
        "test_trms_models",
    ),
    (
        M + "kernels/rotondo2013.py",
        "        - K[K_OV] * W_v\n",
        "        - K[K_OH] * W_v\n",
        "rotondo2013: pitch damping with the yaw coefficient",
        "test_trms_models",
    ),
    (
        M + "kernels/rotondo2013.py",
        "return forward * w * w if w >= 0.0 else -reverse * w * w",
        "return forward * w * w if w >= 0.0 else -forward * w * w",
        "rotondo2013: reverse thrust with the forward coefficient",
        "test_trms_models",
    ),
    (
        M + "kernels/tastemirov2017.py",
        "ddpsi = (q_psi + h * q_phi / j) / (K[IPSI] - it1 - h * h / j)",
        "ddpsi = (q_psi + h * q_phi / j) / (K[IPSI] - it1 - h / j)",
        "tastemirov2017: the published pitch denominator H/J for H^2/J",
        "test_trms_models",
    ),
    (
        M + "kernels/tastemirov2017.py",
        "dwm = (t_m - im1 * ddphi * c) / im1",
        "dwm = (t_m + im1 * ddphi * c) / im1",
        "tastemirov2017: the main rotor's reaction term sign",
        "test_trms_models",
    ),
    (
        M + "trms/rotondo2013.py",
        "return (self.K_B - self.K_A) / m, -self.K_C / m",
        "return (self.K_A - self.K_B) / m, -self.K_C / m",
        "rotondo2013 in MuJoCo: centre of mass on the wrong side",
        "test_trms_models",
    ),
    (
        M + "plants/mujoco_models.py",
        "main_thrust = (f0[1] + 4 * f_mid[1] + f1[1]) / 6.0",
        "main_thrust = f0[1]",
        "rotondo2013 in MuJoCo: thrust at the step's start, not its mean",
        "test_trms_models",
    ),
    (
        M + "kernels/tastemirov2017.py",
        "- (t_m + crm * sq(wm)) * c",
        "- t_m * c",
        "tastemirov2017: the main rotor's air drag reacting on the beam",
        "test_trms_models",
    ),
    (
        M + "plants/mujoco_models.py",
        "[p.Hy, p.Ipsi - p.It1, p.Hz],",
        "[p.Hy, p.Ipsi, p.Hz],",
        "tastemirov2017 in MuJoCo: the tail rotor's spin inertia counted twice in pitch",
        "test_trms_models",
    ),
    (
        M + "plants/mujoco_models.py",
        "mujoco.mj_applyFT(m, d, zero, -drag * d.xaxis[joint], d.xipos[body], body, d.qfrc_passive)",
        "mujoco.mj_applyFT(m, d, zero, drag * d.xaxis[joint], d.xipos[body], body, d.qfrc_passive)",
        "tastemirov2017 in MuJoCo: rotor drag with the wrong sign",
        "test_trms_models",
    ),
    (
        M + "kernels/identified.py",
        "return (m_yaw - inertia_yaw * rest_acceleration) / lever",
        "return (m_yaw + inertia_yaw * rest_acceleration) / lever",
        "identified model's cross-reaction feed-forward with the wrong sign",
        "test_trms_models",
    ),
    (
        M + "kernels/identified.py",
        "x = rk4(code, K, x, u_tail, u_main, 0.0, 0.0, dt)",
        "x = rk4(code, K, x, u_tail, u_main, 0.0, 0.0, 0.5 * dt)",
        "identified model's rotor estimate at half the step",
        "test_trms_models",
    ),
    (
        M + "trms/base.py",
        "return w, -b / (2 * w)",
        "return w, -b / w",
        "characteristics: damping ratio off by 2",
        "test_trms_models",
    ),
    (
        M + "trms/base.py",
        '"main_moment_1V": i_pitch * (main[1] - acc0[1]),',
        '"main_moment_1V": i_yaw * (main[1] - acc0[1]),',
        "characteristics: main moment with the yaw inertia",
        "test_trms_models",
    ),
    (
        M + "kernels/conditions.py",
        "return start + resolution * round((angle - start) / resolution)",
        "return start + resolution * math.floor((angle - start) / resolution)",
        "encoder truncates instead of reading the nearest count",
        "test_conditions",
    ),
    (
        M + "control/conditions.py",
        "self.line = [0.0] * (2 * samples)",
        "self.line = [0.0] * (2 * max(samples - 1, 0))",
        "delay one sample short",
        "test_conditions",
    ),
    (
        M + "control/conditions.py",
        "super().__init__(h, math.exp(-bandwidth * h))",
        "super().__init__(h, math.exp(-0.5 * bandwidth * h))",
        "filtered rate at half its bandwidth",
        "test_conditions",
    ),
    (
        M + "kernels/conditions.py",
        "z1 = z1 - h * c2 * sign",
        "z1 = z1 + h * c2 * sign",
        "Levant's differentiator: the integral term's sign",
        "test_conditions",
    ),
    (
        M + "kernels/conditions.py",
        "b = math.sqrt(1.0 - a * a)",
        "b = 1.0 - a",
        "band-limited noise without its variance-preserving gain",
        "test_conditions",
    ),
    (
        M + "kernels/mujoco_inputs.py",
        "return m1 * inv_lm, m2 * inv_lt, filters, tau1, tau2, f_yaw, gyro + d_pitch",
        "return m1 * inv_lm, m2 * inv_lt, filters, tau1, tau2, f_yaw, gyro - d_pitch",
        "MuJoCo: the pitch disturbance with the wrong sign",
        "test_conditions",
    ),
    (
        M + "kernels/standard.py",
        "- cr + d_yaw) / I2",
        "- cr + 2 * d_yaw) / I2",
        "analytic plant: the yaw disturbance doubled",
        "test_conditions",
    ),
    (
        M + "kernels/reference.py",
        "return offset + a * (2.0 - 4.0 * cycle), -slope, 0.0",
        "return offset + a * (2.0 - 4.0 * cycle), slope, 0.0",
        "triangle reference: the falling slope's sign",
        "test_conditions",
    ),
    (
        M + "plants/mujoco_plant.py",
        "self._seen = None  # a new state",
        "pass",
        "MuJoCo plant: the state read before a step kept after it",
        "test_result_hashes",
    ),
    (
        M + "rows.py",
        "self.table[:, at : at + m] = block.T",
        "self.table[:, at : at + m] = block.T[::-1]",
        "rows moved into the wrong columns",
        "test_result_hashes",
    ),
    (
        M + "rows.py",
        "offset + 8 * (j * m + a - first)",
        "offset + 8 * (j * m + a)",
        "a spilled column read from the wrong place in later blocks",
        "test_long_runs",
    ),
    (
        M + "rows.py",
        "        self.send()  # the recorder has every row before it leaves memory",
        "        pass",
        "rows spilled before the recorder had them",
        "test_long_runs",
    ),
    (
        M + "rows.py",
        "        self.flush()\n        self.send()\n        if self.file is None:",
        "        self.flush()\n        if self.file is None:",
        "the recorder never gets the last rows",
        "test_long_runs",
    ),
    (
        M + "engines/fused.py",
        "y_e1, y_e2, y_s, y_xd1, y_sat)",
        "y_e1, y_e2, y_s, y_xd1, p_sat)",
        "fused loop: yaw's law frozen by the main motor's saturation",
        "test_fused",
    ),
    (
        M + "engines/fused.py",
        "S, u_tail, u_main, a_m, a_t, q[qp], v[vy], v[vp], yaw_acc, d_yaw, d_pitch, half",
        "S, u_tail, u_main, a_m, a_t, q[qp], v[vy], v[vp], 0.0, d_yaw, d_pitch, half",
        "fused loop: the gyroscopic moment at the step's start",
        "test_fused",
    ),
    (
        M + "engines/fused.py",
        "y_xd1, p_xd1 = ry, rp",
        "y_xd1, p_xd1 = rp, ry",
        "fused loop: each axis integrates the other's reference",
        "test_fused",
    ),
    (
        M + "engines/fused.py",
        "y_sat, p_sat = sat_tail, sat_main  # conditional integration",
        "y_sat, p_sat = sat_main, sat_tail  # conditional integration",
        "fused loop: each axis frozen by the other motor's saturation",
        "test_fused",
    ),
    (
        M + "engines/batch.py",
        "        if not np.array_equal(stacked, np.broadcast_to(ref, stacked.shape), equal_nan=True):",
        "        if name != 'dof_damping' and not np.array_equal(stacked, np.broadcast_to(ref, stacked.shape)):",
        "MuJoCo lanes: a lane's own damping not written into the batch (expand)",
        "test_batch",
    ),
    (
        M + "kernels/law.py",
        "yki, yE, yri, ye1, ye2, ys, yr, saturated_tail)",
        "yki, yE, yri, ye1, ye2, ys, yr, saturated_main)",
        "lanes' control step: yaw's law frozen by the main motor's saturation",
        "test_batch",
    ),
    (
        M + "engines/batch.py",
        "(c.kp, c.kd, c.ki, c.E, c.ref_integral, lm)",
        "(c.kd, c.kp, c.ki, c.E, c.ref_integral, lm)",
        "batch: a lane's kp and kd swapped in the law's table",
        "test_batch",
    ),
    (
        M + "kernels/standard.py",
        "        dr1 = (k1 * u1 - T10 * r1) / T11\n",
        "        dr1 = (k1 * u1 - T10 * r1) / T10\n",
        "the standard model: the main rotor's lag over the wrong time constant",
        "test_analytic_plant",
    ),
    (
        M + "campaign/spec.py",
        "data = merge(point_data, nested(fixed), Scenario)",
        "data = merge(point_data, {}, Scenario)",
        "campaign: a case's draws not laid over its grid point's scenario",
        "test_campaign",
    ),
    (
        M + "envs/trms.py",
        "            u_tail, u_main = self._delay(u_tail, u_main)\n",
        "            pass\n",
        "environment: the action not delayed as the scenario's controller output is",
        "test_envs",
    ),
    (
        M + "envs/trms.py",
        "            moments = self._disturbance(n)\n",
        "            moments = self._disturbance(n + 1)\n",
        "environment: the disturbance of the next sample pushes the plant",
        "test_envs",
    ),
    (
        M + "kernels/episode.py",
        "return a_tail, a_main, a_tail * tail_limit, a_main * main_limit",
        "return a_tail, a_main, a_tail * main_limit, a_main * main_limit",
        "environment: the tail action scaled by the main motor's limit",
        "test_envs",
    ),
    (
        M + "kernels/episode.py",
        "w_effort * (a_tail * a_tail + a_main * a_main)",
        "w_effort * (a_tail * a_tail + a_main * a_main) ** 0.5",
        "environment: the effort term not squared",
        "test_envs",
    ),
    (
        M + "fit/problem.py",
        "                return float(theta[at]), float(theta[at + 1])",
        "                return float(theta[at + 1]), float(theta[at])",
        "fit: an experiment's fitted initial yaw and pitch swapped",
        "test_fit",
    ),
    (
        M + "fit/problem.py",
        "out[axis] = float(np.sqrt(np.mean(d3 * d3) / 20.0)) if len(d3) else math.nan",
        "out[axis] = float(np.sqrt(np.mean(d3 * d3) / 6.0)) if len(d3) else math.nan",
        "fit: the noise estimated with the second difference's constant",
        "test_fit",
    ),
    (
        M + "fit/problem.py",
        'return np.interp(exp.t, t, tr["yaw"]), np.interp(exp.t, t, tr["pitch"]), tr.diverged',
        'return np.interp(exp.t, t, tr["yaw"]), np.interp(exp.t + 0.01, t, tr["pitch"]), tr.diverged',
        "fit: the model's pitch read one sample late",
        "test_fit",
    ),
    (
        M + "fit/solve.py",
        "    s2 = float(r @ r) / max(m - p, 1)\n",
        "    s2 = float(r @ r) / m\n",
        "fit: the residual variance without its lost degrees of freedom",
        "test_fit",
    ),
    (
        M + "kernels/actuation.py",
        "    return kc * T0 / Tp * tau1 + kc * (1.0 - T0 / Tp) * lag\n",
        "    return kc * T0 / Tp * tau1 + kc * (1.0 + T0 / Tp) * lag\n",
        "the cross-reaction model's lagged part with the wrong sign",
        "test_models_and_options",
    ),
    (
        M + "kernels/reference.py",
        "    return out0, out1, out2, r + a * d1, r + a * d2 + b * d1, r + a * d3 + b * d2 + c * d1\n",
        "    return out0, out1, out2, r + a * d1, r + a * d2 + b * d1, r + a * d3 + b * d2\n",
        "the prefilter's third state without its (wh)^2/2 coupling",
        "test_reference",
    ),
    (
        M + "kernels/actuation.py",
        "        main_tau = motor_advance(main_tau, main_gain, main_decay, u_main)\n",
        "        main_tau = motor_advance(main_tau, main_gain, tail_decay, u_main)\n",
        "the main motor's model decays as the tail motor",
        "test_models_and_options",
    ),
    (
        M + "config.py",
        "            if not isinstance(target.get(k), dict):\n                target[k] = {}\n",
        "            if not isinstance(target.get(k), dict):\n"
        "                target[k] = v\n                continue\n",
        "scenarios: an override's table linked into the merge, so later overrides write into the caller's dict",
        "test_scenarios",
    ),
    (
        M + "engines/batch_kernel.py",
        "Rp, times[1, i], values[1, i], held_n[1, i], step * dt, x[7], x[8], x[9]",
        "Rp, times[1, i], values[1, i], held_n[1, i], step * dt, x[7], x[7], x[9]",
        "MuJoCo lanes: the pitch prefilter's second state read from its first",
        "test_batch",
    ),
    (
        M + "campaign/spec.py",
        "spawn_key=(case, zlib.crc32(name.encode()))",
        "spawn_key=(zlib.crc32(name.encode()),)",
        "campaign: every case gets the same draw",
        "test_campaign",
    ),
    (
        M + "campaign/spec.py",
        "relative[n] = _value_at(data, n, where) * factor",
        "relative[n] = factor",
        "campaign: a relative draw not scaled by the base value",
        "test_campaign",
    ),
    (
        M + "campaign/run.py",
        "after = t >= success.settled_from(duration) - 1e-12",
        "after = t >= 0.0",
        "campaign: success judged over the whole run, not after settle_by",
        "test_campaign",
    ),
    (
        M + "campaign/report.py",
        "centre = (p + Z * Z / (2 * n)) / (1 + Z * Z / n)",
        "centre = p",
        "campaign: the Wald centre for Wilson's",
        "test_campaign",
    ),
    (
        M + "campaign/sweep.py",
        "    done = store.done()",
        "    done = set()",
        "campaign: a resumed sweep runs every shard again",
        "test_campaign",
    ),
    (
        M + "engines/loop.py",
        'diverged = _failure(t, n, f"the plant failed at t = {t:.6g} s: {exc}")',
        "continue",
        "a failed MuJoCo step is ignored",
        "test_outputs_and_faults",
    ),
    (
        M + "control/controller.py",
        "boundary_layer=phi, dead_zone=max(config.dead_zone, phi))",
        "boundary_layer=phi, dead_zone=config.dead_zone)",
        "the boundary-layer baseline adapts inside its layer",
        "test_controller",
    ),
    (
        M + "control/conditions.py",
        "        noise_yaw, noise_pitch, _, _ = streams(c.seed)",
        "        noise_pitch, noise_yaw, _, _ = streams(c.seed)",
        "the two axes' noise streams swapped",
        "test_conditions",
    ),
    (
        M + "campaign/report.py",
        'key=lambda i: (bool(data["success"][i]), -err[i], data["run"][i])',
        'key=lambda i: (bool(data["success"][i]), err[i], data["run"][i])',
        "campaign: the worst runs in reverse order",
        "test_campaign",
    ),
    (
        M + "fit/solve.py",
        "corr = cov / np.outer(sd, sd)",
        "corr = cov / np.outer(sd, sd[::-1])",
        "fit: the correlation normalised by the reversed vector",
        "test_fit",
    ),
    (
        M + "envs/trms.py",
        "obs = np.array([*seen, ry, rp, ry_d, rp_d, ry_dd",
        "obs = np.array([*seen, ry, rp, rp_d, ry_d, ry_dd",
        "environment: the two reference rates swapped in the observation",
        "test_envs",
    ),
    (
        M + "campaign/sweep.py",
        '"base_scenario": to_dict(load(campaign.base) if not isinstance(campaign.base, Scenario) else campaign.base),',
        '"base_scenario": {},',
        "campaign: the resume key without the base scenario",
        "test_campaign",
    ),
    (
        M + "campaign/sweep.py",
        "                if self._key_of(p) == self.key:",
        "                if True:",
        "campaign: a shard taken whatever campaign wrote it",
        "test_campaign",
    ),
    (
        M + "campaign/sweep.py",
        "        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)",
        "        pass",
        "campaign: a second sweep into a busy directory not refused",
        "test_campaign",
    ),
    (
        M + "fit/solve.py",
        "        elif white[axis] < WHITE_P:",
        "        elif white[axis] < 0.0:",
        "fit: the whiteness test never fails",
        "test_fit",
    ),
    (
        M + "kernels/identified.py",
        "out_main = u_main + ((target_main - x[im]) / lag - base[im]) / slope",
        "out_main = u_main + ((target_main - x[im]) * lag - base[im]) / slope",
        "identified model's lag compensation: Tc multiplied, not divided",
        "test_trms_models",
    ),
    (
        M + "kernels/step.py",
        "sensors, noise[0], noise[1], y_rate",
        "sensors, noise[0], noise[0], y_rate",
        "lanes' control step: the pitch noise read from the yaw stream",
        "test_batch",
    ),
    (
        M + "engines/batch_kernel.py",
        "xm, failed = _model_advance(code, Kl, xm, ut, um, d_yaw, d_pitch, h, substeps, low, high)",
        "xm, failed = _model_advance(code, Kl, xm, um, ut, d_yaw, d_pitch, h, substeps, low, high)",
        "lanes: an identified model's voltages swapped",
        "test_batch",
    ),
    (
        M + "envs/lanes.py",
        "            S, noise[i, 0, step], noise[i, 1, step], (r[0, 0]",
        "            S, noise[i, 0, step], noise[i, 0, step], (r[0, 0]",
        "vector environment: the pitch noise read from the yaw stream",
        "test_envs",
    ),
    (
        M + "envs/lanes.py",
        "        truncated[i] = not terminated[i] and step >= n_steps[i]\n",
        "        truncated[i] = not terminated[i] and step > n_steps[i]\n",
        "vector environment: an episode one step too long",
        "test_envs",
    ),
    (
        M + "kernels/conditions.py",
        "        seen_pitch += noise_pitch\n",
        "        seen_pitch += noise_yaw\n",
        "sensors: the pitch noise read from the yaw stream",
        "test_conditions",
    ),
    (
        M + "kernels/bounds.py",
        "abs(yaw) <= max_angle and abs(pitch) <= max_angle and",
        "abs(yaw) <= max_angle and abs(pitch) <= max_rate and",
        "the bound check: pitch held to the rate bound",
        "test_kernels",
    ),
    (
        M + "control/actuation.py",
        "    model, p = MODELS[belief.name], belief.params",
        "    model, p = MODELS[belief.name], scenario.params",
        "the controller's model-based parts read the plant's truth, not its model",
        "test_controller_model",
    ),
    (
        M + "scenarios.py",
        '    start = {"name": plant_model, "params": dict(data["params"])}',
        '    start = {"name": "standard", "params": dict(_default_data()["params"])}',
        "the controller's model no longer follows the plant's where not given",
        "test_controller_model",
    ),
    (
        M + "campaign/spec.py",
        "self.grid_points[point]), self.controller_model(point), nested(fixed)]",
        "self.grid_points[point]), nested(fixed)]",
        "campaign: a drawn plant model hands the controller that model",
        "test_controller_model",
    ),
    (
        M + "engines/batch_kernel.py",
        "                           believed, Kbl, m_act,",
        "                           code, Kl, m_act,",
        "lanes: the actuation of the plant's model, not the controller's",
        "test_batch",
    ),
    (
        M + "control/conditions.py",
        "    return 3.0 * q - 3.0 * q * q + q**3, (3.0 * q * q - 1.5 * q**3) / h, q**3 / (h * h)",
        "    return 3.0 * q - 3.0 * q * q + q**3, (3.0 * q * q - 1.5 * q**3) / h, q**3 / h",
        "ESO: the disturbance gain one h short",
        "test_observers",
    ),
    (
        M + "control/conditions.py",
        "    Q[2, 2] += sigma_d**2 * h",
        "    Q[2, 2] += sigma_d**2",
        "Kalman: the disturbance's random walk per sample without h",
        "test_observers",
    ),
    (
        M + "kernels/conditions.py",
        "    a = v + z3\n",
        "    a = v\n",
        "observers: the estimated disturbance left out of the prediction",
        "test_observers",
    ),
    (
        M + "kernels/law.py",
        "        return u_pid + u_r - d, e1, e2, s, lm",
        "        return u_pid + u_r + d, e1, e2, s, lm",
        "disturbance feed-forward adds the estimate",
        "test_observers",
    ),
    (
        M + "kernels/step.py",
        "y_rate, p_rate = advance(sensors, y_rate, p_rate, v_yaw, v_pitch)",
        "y_rate, p_rate = advance(sensors, y_rate, p_rate, v_pitch, v_yaw)",
        "lanes' control step: each observer fed the other axis's command",
        "test_batch",
    ),
    (
        M + "campaign/tune.py",
        "    return [(sum(s) / len(s), float(np.mean(e))) for s, e in zip(successes, iae)]",
        "    return [(sum(s) / (len(s) + 1), float(np.mean(e))) for s, e in zip(successes, iae)]",
        "tune: the success rate over one run too many",
        "test_tune",
    ),
    (
        M + "campaign/tune.py",
        "    fresh_draws = [dataclasses.replace(c, seed=c.seed + held_out_seed - campaign.seed) for c in pooled]",
        "    fresh_draws = pooled",
        "tune: the held-out success measured on the training draws",
        "test_tune",
    ),
    (
        M + "campaign/tune.py",
        "            fresh[k] = evaluate(pooled, [c])[0]",
        "            fresh[k] = evaluate(campaign, [c])[0]",
        "tune: the --also campaigns left out of the evaluations",
        "test_tune",
    ),
    (
        M + "kernels/conditions.py",
        "        return u - dead_zone if u > 0.0 else u + dead_zone",
        "        return u + dead_zone if u > 0.0 else u - dead_zone",
        "the motors' dead zone adds its width",
        "test_kernels",
    ),
    (
        M + "control/conditions.py",
        "        steps = (2.0 * tail_limit / 2**bits, 2.0 * main_limit / 2**bits) if bits else (0.0, 0.0)",
        "        steps = (tail_limit / 2**bits, 2.0 * main_limit / 2**bits) if bits else (0.0, 0.0)",
        "the tail's DAC levels half as far apart",
        "test_batch",
    ),
    (
        M + "kernels/bounds.py",
        "        return high, min(rate, 0.0)",
        "        return high, rate",
        "pitch stop: the rate into the upper stop kept",
        "test_kernels",
    ),
    (
        M + "kernels/identified.py",
        "        if not low <= x[ip] <= high:  # the beam at a stop",
        "        if False:  # the beam at a stop",
        "an identified model's analytic form without its pitch stops",
        "test_analytic_plant",
    ),
    (
        M + "kernels/reference.py",
        "        speed = min(speed, max_rate)",
        "        speed = max(speed, max_rate)",
        "rate-limited reference: the limit a floor",
        "test_reference",
    ),
    (
        M + "kernels/reference.py",
        "        speed = min(speed, braking_speed(max_accel, h, abs(e)))",
        "        speed = min(speed, math.sqrt(2.0 * max_accel * abs(e)))",
        "rate-limited reference: the continuous braking curve (overshoots by a sample's braking)",
        "test_reference",
    ),
    (
        M + "engines/batch.py",
        '    x0 = REF.index("x0")  # each axis\'s filter starts at its initial output',
        "    x0 = -1  # each axis's filter starts at its initial output",
        "MuJoCo lanes: the reference filters started from the table's last column",
        "test_batch",
    ),
    (
        M + "campaign/sweep.py",
        '"code": code_fingerprint(), ',
        "",
        "campaign: the resume key without the code (an edited module resumes old shards)",
        "test_campaign",
    ),
    # ---- the controller interface and the standard controllers (issue 31) ----
    (
        M + "kernels/dual.py",
        "sin=_lift(math.sin, math.cos)",
        "sin=_lift(math.sin, lambda a: 1.01 * math.cos(a))",
        "linearize: the derivative of sin 1 % off",
        "test_standard_controllers",
    ),
    (
        M + "control/lqi.py",
        "y[1] - r[3], y[2] - r[1]",
        "r[3] - y[1], y[2] - r[1]",
        "LQI/MPC: the pitch deviation's sign flipped",
        "test_standard_controllers",
    ),
    (
        M + "control/linear.py",
        "z = o.integral / self.dt",
        "z = o.integral",
        "LQI/MPC: the integrators' weight without the sample time",
        "test_standard_controllers",
    ),
    (
        M + "control/lqi.py",
        "z0 = x[3] if saturated_tail else x[3] + x[5]",
        "z0 = x[3] if saturated_tail else x[3] - x[5]",
        "LQI: the integrators sum the error with the wrong sign",
        "test_standard_controllers",
    ),
    (
        M + "control/mpc.py",
        "Qbar = [g.Q] * (N - 1) + [g.S]",
        "Qbar = [g.Q] * N",
        "MPC: the terminal weight Q, not the Riccati solution",
        "test_standard_controllers",
    ),
    # ---- the benchmark (issue 32) ----
    (
        M + "kernels/step.py",
        "held_voltages(v_yaw, v_pitch, volts[0], volts[1])",
        "held_voltages(v_yaw, v_pitch, volts[1], volts[0])",
        "lanes: a voltage controller's tail and main limits swapped",
        "test_controller_interface",
    ),
    (
        M + "campaign/tune.py",
        "best[-1 - last] - best[-1] < eps",
        "best[-last] - best[-1] < eps",
        "tune: the plateau rule looks one generation short",
        "test_bench",
    ),
    (
        M + "campaign/tune.py",
        "if inside and start else None",
        "if inside else None",
        "tune: the base values a candidate even with no start asked",
        "test_bench",
    ),
    (
        M + "summary.py",
        "np.sum(np.abs(np.diff(u)))",
        "np.abs(np.sum(np.diff(u)))",
        "summary: the total variation as the net change",
        "test_metrics",
    ),
    (
        M + "campaign/run.py",
        "worst <= 2.0 * success.tolerance",
        "worst <= 3.0 * success.tolerance",
        "judge: success at three times the tolerance for twice",
        "test_metrics",
    ),
    (
        M + "bench/__init__.py",
        'total(r, "saturated_fraction", 2.0) / 2.0',
        'total(r, "saturated_fraction", 2.0)',
        "bench: the saturated share summed over the motors, not averaged",
        "test_bench",
    ),
    (
        M + "campaign/tune.py",
        "rest = 0.0 if stopped is None else max(duration - float(stopped), 0.0)",
        "rest = 0.0",
        "tune's cost: a diverged run's IAE only up to the divergence (diverging early the cheapest failure)",
        "test_bench",
    ),
    (
        M + "campaign/tune.py",
        "return len(best) > last and best[-1] < 1.0 and best[-1 - last] - best[-1] < eps",
        "return len(best) > last and best[-1 - last] - best[-1] < eps",
        "tune: a plateau before any candidate has succeeded",
        "test_bench",
    ),
    (
        M + "bench/__init__.py",
        'c = dataclasses.replace(c, fixed={**c.fixed, **values, "plant.kind": plant})',
        "c = dataclasses.replace(c, fixed={**c.fixed, **values})",
        "bench: the MuJoCo column judged on the analytic plants",
        "test_bench",
    ),
    (
        M + "bench/__init__.py",
        'return min(range(len(judged)), key=lambda s: (judged[s]["best_objective"][-1], s))',
        'return max(range(len(judged)), key=lambda s: (judged[s]["best_objective"][-1], s))',
        "bench: the MuJoCo column judges the worst-trained seed",
        "test_bench",
    ),
    (
        M + "control/super_twisting.py",
        "v = r_dd + c_slope * e2 + k1 * math.sqrt(abs(s)) * sgn + w",
        "v = r_dd + c_slope * e2 + k1 * abs(s) * sgn + w",
        "super-twisting: |s| for |s|^(1/2)",
        "test_standard_controllers",
    ),
    (
        M + "control/super_twisting.py",
        "w_yaw += dt * c[2] *",
        "w_yaw += 2.0 * dt * c[2] *",
        "super-twisting: the integral term at twice k2",
        "test_standard_controllers",
    ),
    (
        M + "campaign/engines.py",
        'futures[c.submit(function, *args, pure=False, key=f"{key}-{i}-{uuid.uuid4().hex[:8]}")] = k',
        'futures[c.submit(function, *args, pure=False, key=f"{key}-{i}-{uuid.uuid4().hex[:8]}")] = calls[-1 - i][0]',
        "Dask: each task's result handed back under another call's key",
        "test_tune",
    ),
    (
        M + "registry.py",
        '        if head in ("kind", "options", "model") or rest in read or head in read:',
        "        if True:",
        "a setting the controller does not read accepted",
        "test_controller_interface",
    ),
    (
        M + "engines/batch_kernel.py",
        '{"law_output": out, "law_update": upd}',
        '{"law_output": out}',
        "a kernel controller's lanes run the law's update, not its own",
        "test_controller_interface",
    ),
    (
        M + "linearization.py",
        "        if np.max(np.abs(residual)) < 1e-13:\n            break",
        "        break",
        "linearize: the trim's Newton iteration stopped at its start",
        "test_standard_controllers",
    ),
]


def run_tests(copy: Path, selection: list[str]) -> str | None:
    """The first failing test's id, or None if all pass."""
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "--no-header", "-rf", *selection]
    # the tests' own subprocesses (the CLI end to end) must import the broken copy too
    env = dict(os.environ, PYTHONPATH=str(copy))
    r = subprocess.run(cmd, cwd=copy, capture_output=True, text=True, timeout=1800, env=env)
    if r.returncode == 0:
        return None
    for line in r.stdout.splitlines():
        if line.startswith(("FAILED ", "ERROR ")):
            return line.split()[1].split(" - ")[0]
    return f"exit {r.returncode}"


def main(argv: list[str]) -> int:
    chosen = [m for m in MUTANTS if not argv or any(a in m[0] or a in m[3] for a in argv)]
    results = []
    with tempfile.TemporaryDirectory(prefix="smpid-mutants-") as tmp:
        copy = Path(tmp) / "repo"
        shutil.copytree(ROOT, copy, symlinks=True, ignore=shutil.ignore_patterns(".venv", ".git", "*.egg-info"))
        for path, old, new, what, first in chosen:
            target = copy / path
            original = target.read_text()
            if original.count(old) != 1:
                raise SystemExit(f"{path}: the line to break must occur once: {old!r}")
            target.write_text(original.replace(old, new))
            try:
                caught = run_tests(copy, [f"tests/{first}.py"]) or run_tests(copy, ["tests"])
            finally:
                target.write_text(original)
            results.append((path, what, caught))
            print(f"{'caught' if caught else 'SURVIVED':8}  {path}: {what}  <- {caught or '-'}", flush=True)
    survived = [r for r in results if r[2] is None]
    print("\n| module | the break | caught by |\n|---|---|---|")
    for path, what, caught in results:
        test = f"`{caught.removeprefix('tests/')}`" if caught else "**survived**"
        print(f"| `{path.removeprefix(M)}` | {what} | {test} |")
    print(f"\n{len(results) - len(survived)} of {len(results)} mutants caught")
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
