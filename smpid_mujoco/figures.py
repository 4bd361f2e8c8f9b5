"""Figures of one run and of one comparison, headless (``simulate --plot F.png``, ``compare --plot F.png``).

matplotlib (the ``plots`` extra) draws through its Agg backend into PNG bytes, made before any file is
written; :func:`require` says what is missing before a run starts.
"""

from __future__ import annotations

import io

from .errors import InputError


def require(option: str = "--plot") -> None:
    """An InputError naming ``option`` where matplotlib is not installed (checked before a run)."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise InputError(option, "needs matplotlib: pip install 'smpid-mujoco[plots]'") from None


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")  # no display, whatever the environment says
    import matplotlib.pyplot as plt

    return plt


def _png(fig, plt) -> bytes:
    buffer = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buffer, format="png", dpi=100)
    plt.close(fig)
    return buffer.getvalue()


def run_figure(tr, title: str) -> bytes:
    """One run: each angle against its reference (closed loop), the plant's inputs, and the adapted gains
    (where the controller has them), against time."""
    plt = _pyplot()
    closed = tr.meta.get("mode") == "closed-loop"
    gains = closed and "kp_yaw" in tr.arrays and len(tr["kp_yaw"]) == len(tr)
    rows = 3 if gains else 2
    fig, axes = plt.subplots(rows, 2, figsize=(11, 2.8 * rows), sharex=True, squeeze=False)
    t = tr["t"]
    unit = tr.meta["plant"].get("input_unit", "")
    for col, (axis, u) in enumerate((("yaw", "u_tail"), ("pitch", "u_main"))):
        ax = axes[0][col]
        ax.plot(t, tr[axis], "C0", lw=1.2, label=axis)
        if closed:
            ax.plot(t, tr[f"{axis}_ref"], "k--", lw=1, label="reference")
        ax.set_ylabel(f"{axis} [rad]")
        ax.legend(fontsize=8)
        axes[1][col].plot(t, tr[u], "C1", lw=1)
        axes[1][col].set_ylabel(f"{u} [{unit}]")
        if gains:
            for g, color in (("kp", "C2"), ("kd", "C3"), ("ki", "C4")):
                axes[2][col].plot(t, tr[f"{g}_{axis}"], color, lw=1, label=g)
            axes[2][col].set_ylabel(f"{axis} gains")
            axes[2][col].legend(fontsize=8)
        axes[-1][col].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    return _png(fig, plt)


def comparison_figure(result, title: str) -> bytes:
    """One comparison: per case (a row), every trace's yaw and pitch overlaid, the measured trace in black."""
    plt = _pyplot()
    cases = result.cases
    fig, axes = plt.subplots(len(cases), 2, figsize=(11, 2.8 * len(cases)), squeeze=False)
    for row, case in zip(axes, cases):
        for ax, axis in zip(row, ("yaw", "pitch")):
            for k, tr in enumerate(case.traces):
                style = {"color": "k", "lw": 0.8, "ls": ":"} if tr.label == "measured" else {"color": f"C{k}"}
                ax.plot(tr.t, getattr(tr, axis), lw=style.pop("lw", 1.1), label=tr.label, **style)
            ax.set_title(f"{case.name}: {axis}", fontsize=9)
            ax.set_ylabel(f"{axis} [rad]")
            ax.set_xlabel("t [s]")
        row[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    return _png(fig, plt)
