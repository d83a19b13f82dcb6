"""Experiments: sweeps of training runs from a YAML spec, and their statistical report.

* `adapters.sweeps.spec`: a grid of methods x advisor libraries x variants x seeds
  on one base configuration, expanded into runs with stable folder names;
* `adapters.sweeps.runner`: runs them in a pool of processes, resumably;
* `adapters.sweeps.report`: final performance (mean of the last evaluations), IQM
  with stratified-bootstrap confidence intervals, probability of improvement, time to a
  threshold, learning curves and advisor usage (rliable, matplotlib).
* `adapters.sweeps.machine`: the machine a measurement ran on, in one line.
"""
