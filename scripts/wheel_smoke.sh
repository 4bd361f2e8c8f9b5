#!/usr/bin/env bash
# The wheel works where no checkout is: build it, install it into a fresh venv, and run the
# main jobs from an empty temporary directory (models and scenarios come from the package).
set -euo pipefail
python=${1:-python3}
here=$(cd "$(dirname "$0")/.." && pwd)
lock=${2:+$(cd "$(dirname "$2")" && pwd)/$(basename "$2")}  # the constraints file, if any (make test's lock)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT INT TERM HUP
"$python" -m pip wheel --quiet --no-deps --wheel-dir "$work/dist" "$here" 2>&1 | { grep -v "^WARNING: Location" || true; }
"$python" -m venv "$work/venv"
"$work/venv/bin/python" -m pip install --quiet ${lock:+-c "$lock"} "$work"/dist/*.whl 2>&1 | { grep -v "^WARNING: Location" || true; }
mkdir "$work/run" && cd "$work/run"
"$work/venv/bin/smpid-mujoco" simulate --duration 0.5 --out run.npz --rrd run.rrd > simulate.txt
"$work/venv/bin/smpid-mujoco" simulate --scenario trms-rotor --duration 0.5 > trms_rotor.txt
"$work/venv/bin/smpid-mujoco" simulate --scenario trms-rotor-models --plant mujoco --duration 0.5 > models.txt
"$work/venv/bin/smpid-mujoco" simulate --scenario lab --duration 0.5 > lab.txt
"$work/venv/bin/smpid-mujoco" compare --profiles steps --no-closed-loop --duration 0.5 > compare.txt
printf 'cases = 2\nworst = 1\n[vary]\nparams.I1 = {relative = 0.1}\n[grid]\nrun.duration = [0.5]\n' > sweep.toml
"$work/venv/bin/smpid-mujoco" sweep sweep.toml --out sweep --quiet 2> sweep.txt
test -s sweep/cases.parquet && test -s sweep/summary.md && test -s sweep/worst.rrd
"$work/venv/bin/smpid-mujoco" excite --out u.csv --duration 2 > excite.txt
# fit needs the fit extra (scipy, mujoco[sysid]); without it: one line, exit 2
if "$work/venv/bin/smpid-mujoco" fit --inputs u.csv --measured u.csv --params I1 --out f.toml 2> fit.txt; then exit 1; fi
grep -q "needs the fit extra" fit.txt
# tune's optimiser is the campaign extra's (cmaes): without it, one line, exit 2, nothing made
rc=0; "$work/venv/bin/smpid-mujoco" tune sweep.toml --fields controller.pitch.lam=10:60 --budget 100 --out t 2> tune.txt || rc=$?
test "$rc" -eq 2 && grep -q "needs cmaes: pip install 'smpid-mujoco\[campaign\]'" tune.txt && test "$(wc -l < tune.txt)" -eq 1 && test ! -e t
"$work/venv/bin/python" -c "
import smpid_mujoco as sm
tr = sm.simulate(sm.load_scenario('paper', overrides={'run.duration': 0.5}))
assert len(tr) == 500 and tr.diverged is None, tr.diverged
assert sm.load_campaign('robustness').runs == 3000  # the README's studies ship with the package, by name
"
"$work/venv/bin/rerun" rrd verify run.rrd > /dev/null 2>&1
test "$(ls -A)" = "$(printf 'compare.txt\nexcite.txt\nfit.txt\nlab.txt\nmodels.txt\nrun.npz\nrun.rrd\nsimulate.txt\nsweep\nsweep.toml\nsweep.txt\ntrms_rotor.txt\ntune.txt\nu.csv')"
head -n 1 simulate.txt
echo "wheel smoke test: passed (installed from $(basename "$work"/dist/*.whl), ran from an empty directory)"
