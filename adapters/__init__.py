"""Adapters: everything above the core library and its learners.

* `adapters.formats`: load advisors from other libraries' files (Stable-Baselines3, TorchRL,
  ONNX) and advice-gym's own, through one registry of formats;
* `adapters.source_tasks`: the modified MuJoCo and dm_control tasks that advisors come from;
* `adapters.agents`: agents we did not write, learning from a `GuidedEnv` (Stable-Baselines3);
* `adapters.runs`: a run's task and advisor library, built from its configuration;
* `adapters.sweeps`: sweep specs, their checks and record, the local and Ray runners, the
  statistics, reports and verdicts;
* `adapters.cli`: the ``advice-gym`` command.

This package imports `advice_gym`, never the reverse. Each heavy library
(Stable-Baselines3, TorchRL, ONNX Runtime, Ray, rliable) is imported only by the module that
needs it.
"""
