"""The engines: what runs a scenario's loop.

- loop.py: ``simulate`` — the readable loop, any plant, any policy (closed loop or a replay);
- fused.py: the MuJoCo closed loop as one tight loop (the same kernels, in local variables);
- batch.py and batch_kernel.py: many runs in lockstep as lanes — analytic (every model) and MuJoCo
  (``mujoco.batch``) — compiled by numba where it is installed.

docs/architecture.md gives the layers; the applications (campaign/, fit/, envs/, the command line) use these.
"""
