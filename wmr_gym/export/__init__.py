"""Export a policy to C99 for a microcontroller (float32, or fixed point for the classical laws) and a trained
network to ONNX; ``python -m wmr_gym.export --help`` for the command line.

Modules: ``common`` (what both C exports share), ``c_float``, ``c_fixed``, ``onnx``, ``api`` (``export`` and the
command line)."""

from wmr_gym.export.api import export, main
from wmr_gym.export.c_fixed import generate_fixed_c
from wmr_gym.export.c_float import generate_c
from wmr_gym.export.onnx import export_onnx

__all__ = ["export", "export_onnx", "generate_c", "generate_fixed_c", "main"]
