"""Adapters: load advisors from other libraries and build the source tasks they come from.

This package imports `advice_gym`, never the reverse. Each heavy library
(Stable-Baselines3, TorchRL, ONNX Runtime) is imported only by the module that needs it.
"""
