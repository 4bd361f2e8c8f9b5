"""Every command line of README.md and docs/ runs as printed: each shell block's lines, in the page's
order, in a fresh directory per page (so a line may use what an earlier one made, as a reader's would),
reduced where slow — runs of at most 0.3 s (a replay: as long as its file), excitations of 4 s,
campaigns of 2 cases, tunings of 144 runs, benches of one task, one seed, 108 runs and no MuJoCo column,
fits of two iterations — and each ends with exit 0 (or 3
where its line says the run fails, 2 where it says it is refused), no traceback; a page's example files
(docs/examples/) are saved beside them, as its reader would. Not run here: ``make`` targets (the Makefile must have
each: checked), ``pip install`` lines, and the live viewers (``--serve``, ``--connect``, ``--spawn``:
tests/test_recording.py runs them against a real receiver)"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LIVE = ("--serve", "--connect", "--spawn")
FAILS = re.compile(r"\bfails\b|exit 3")  # a line whose comment says its run fails (exit 3)
REFUSED = re.compile(r"exit 2")  # a line whose comment says it is refused (bad input: exit 2, one line)


def shell_blocks(page: Path) -> list[str]:
    """The command lines of the page's fenced blocks without a language (or sh/bash/console), comments
    dropped and backslash continuations joined."""
    lines, block, kind = [], None, ""
    for line in page.read_text().splitlines():
        if line.strip().startswith("```"):
            if block is None:
                kind, block = line.strip()[3:].strip(), []
            else:
                if kind in ("", "sh", "bash", "console"):
                    lines += _commands(block)
                block = None
            continue
        if block is not None:
            block.append(line)
    return lines


def _commands(block: list[str]) -> list[str]:
    out, pending = [], ""
    for raw in block:
        line = raw.strip().removeprefix("$ ")
        if not pending and (not line or line.startswith("#")):
            continue
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        out.append(pending + line)
        pending = ""
    return out


def _option(words: list[str], name: str, value: str) -> None:
    """``name value`` in the command, replacing the value where the command gives one."""
    if name in words:
        words[words.index(name) + 1] = value
    else:
        words += [name, value]


def reduced(command: str) -> str:
    """The command with its slow parts reduced (module docstring); the comment kept for FAILS."""
    code, _, comment = command.partition(" #")
    words = shlex.split(code)
    if not words or Path(words[0]).name != "smpid-mujoco":
        return command
    sub = words[1] if len(words) > 1 else ""
    redirect = []
    if ">" in words:  # a shell redirection: kept as written
        at = words.index(">")
        words, redirect = words[:at], words[at:]
    if sub in ("simulate", "compare") and "--inputs" not in words:  # (a replay is as long as its file)
        duration = float(words[words.index("--duration") + 1]) if "--duration" in words else 0.3
        _option(words, "--duration", f"{min(duration, 0.3):g}")
    elif sub == "excite":
        _option(words, "--duration", "4")
    elif sub in ("sweep", "tune"):
        _option(words, "--cases", "2")
        if sub == "tune":
            _option(words, "--budget", "144")
    elif sub == "bench":  # one task, one seed, one draw per model, two generations of the largest space
        for name, value in (
            ("--seeds", "1"),
            ("--cases", "1"),
            ("--held-out-cases", "1"),
            ("--budget", "108"),
            ("--mujoco-cases", "0"),  # the MuJoCo column: test_bench.py's end-to-end bench runs it
        ):
            _option(words, name, value)
        _option(words, "--tasks", words[words.index("--tasks") + 1].split(",")[0] if "--tasks" in words else "steps")
    elif sub == "fit":
        _option(words, "--max-iterations", "2")
        _option(words, "--starts", "1")
    return shlex.join(words) + (" " + " ".join(redirect) if redirect else "") + (f" #{comment}" if comment else "")


def _cases():
    for page in PAGES:
        commands = [c for c in shell_blocks(page) if c.split()[0] in ("smpid-mujoco", "printf")]
        runnable = [c for c in commands if not any(o in c for o in LIVE) and not c.startswith("pip ")]
        if runnable:
            yield pytest.param(page, runnable, id=page.name)


@pytest.mark.slow
@pytest.mark.parametrize("page, commands", list(_cases()))
def test_every_command_line_of_the_page_runs_as_printed(tmp_path, page, commands):
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    env.pop("DISPLAY", None)
    (tmp_path / "results").mkdir()
    for example in (ROOT / "docs" / "examples").glob("*.py"):  # a page's example, saved as its reader would
        (tmp_path / example.name).write_text(example.read_text())
    for command in commands:
        line = reduced(command)
        r = subprocess.run(["bash", "-c", line], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
        allowed = (2,) if REFUSED.search(command) else (0, 3) if FAILS.search(command) else (0,)
        assert r.returncode in allowed, f"{page.name}: {line}\n{r.stderr[-2000:]}"
        assert "Traceback" not in r.stderr, f"{page.name}: {line}\n{r.stderr[-2000:]}"


def test_every_make_target_the_pages_name_exists():
    targets = set(re.findall(r"^([a-z][a-z-]*):", (ROOT / "Makefile").read_text(), re.M))
    named = set()
    for page in PAGES:
        named |= set(re.findall(r"`make ([a-z][a-z-]*)", page.read_text()))
        named |= {c.split()[1] for c in shell_blocks(page) if c.startswith("make ") and len(c.split()) > 1}
    assert named and named <= targets, sorted(named - targets)


def test_the_reductions_keep_the_command():
    assert reduced("smpid-mujoco simulate --scenario lab") == "smpid-mujoco simulate --scenario lab --duration 0.3"
    assert reduced("smpid-mujoco simulate --duration 20 --plant analytic") == (
        "smpid-mujoco simulate --duration 0.3 --plant analytic"
    )
    assert reduced("smpid-mujoco scenarios --show paper > my.toml") == "smpid-mujoco scenarios --show paper > my.toml"
    assert reduced("smpid-mujoco sweep robustness --out r  # 3,000 runs") == (
        "smpid-mujoco sweep robustness --out r --cases 2 # 3,000 runs"
    )
