"""The control layer: checked wrappers over the kernels that a closed loop calls between plant and plant.

- controller.py: the law's and the PID's rows of constants from the config, the controllers (kernels/law.py);
- reference.py: set-points, steps, waveforms and the C^2 prefilter (kernels/reference.py);
- conditions.py: what the controller sees and what pushes the plant (kernels/conditions.py);
- actuation.py: controller outputs to plant inputs, the feed-forwards (kernels/actuation.py, kernels/identified.py).

docs/architecture.md gives the layers; nothing here imports an engine or an application.
"""
