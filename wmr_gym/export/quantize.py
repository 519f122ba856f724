"""A trained actor in integer arithmetic: int16 weights and activations, int32 accumulators, tanh by a table with
linear interpolation; the C of ``python -m wmr_gym.export RUN --fixed-point`` and its bit-exact NumPy twin.

The formats are chosen per layer, in powers of two (``Q<f>``: value * 2^f in an integer):

* the input: the normalised observation (clipped to +-``clip_obs``, 10) in an int32, Q14 (in int16 at Q11 its
  rounding was most of the error);
* a layer's weights in int16, each output row with as many fraction bits as both int16 and the accumulator allow:
  the accumulator, sum_j W_ij x_j + b_i, is an int32 whose worst case (every input at its format's bound, every
  product of one sign) is checked to fit, so it can never overflow, whatever the observation; where that would
  leave a row fewer than 12 fraction bits, the layer's accumulators are int64 instead (one SMLAL per product);
* tanh's output in Q14 (+-1 with a bit of headroom for the next accumulator); tanh itself by a table of 513 Q14
  values over [0, 8] in steps of 1/64, interpolated linearly on the argument in Q14 (error below 1.3e-4), odd
  symmetry, 1 beyond 8;
* ReLU's output in int16, in the finest format that holds the largest activation over calibration inputs (the
  run's normalised observations are near unit variance: standard normal draws, clipped), saturated at its bound;
* the output layer's accumulator converted to float once, for the float squash (PPO's clip, SAC's tanh).

Every shift to a coarser format rounds (a floor would bias each unit by half a step); right shifts of negative
integers are arithmetic, as gcc and clang do on every target; the C and ``FixedPointNetwork.forward`` do the
same integer operations, so they agree bit for bit. On the Cortex-M3 (no DSP extension) a multiply-accumulate is a
halfword load and one MLA: the hidden layers compute eight outputs per pass over the inputs, so each input is
loaded once per eight outputs, their weights interleaved by eights in that order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

INT16_MAX = 32767
INT32_LIMIT = 2**31 - 1
TANH_FRACTION = 14  # tanh's output format
TANH_ARGUMENT_FRACTION = 14  # the table's argument format
TANH_STEP_BITS = 6  # the table's step, 2^-6
TANH_ENTRIES = 8 << TANH_STEP_BITS  # [0, 8) in steps of 1/64: 512 intervals, 513 values
TANH_TABLE = np.round(np.tanh(np.arange(TANH_ENTRIES + 1) / 2**TANH_STEP_BITS) * 2**TANH_FRACTION).astype(np.int64)
RELU_MARGIN = 1.0
WIDE_BELOW = 12  # weight fraction bits below which a layer's accumulator is an int64 instead (SMLAL, not MLA)
CALIBRATION_SAMPLES = 4096
BLOCK = 8  # outputs per pass in the hidden layers
MAX_FRACTION = 24  # a row of tiny weights gets no more than this
INPUT_FRACTION = 14  # the normalised observation in an int32, Q14: the input's rounding dominated at int16's Q11


@dataclass(frozen=True)
class QuantizedLayer:
    """One dense layer in integers: ``weights`` int16 (out, in), row i in Q``weight_fraction[i]`` (per output: a row
    of small weights keeps more bits); ``bias`` row i in the accumulator's format Q(weight_fraction[i] +
    input_fraction); ``activation`` "tanh", "relu" or None (the output layer); ``output_fraction`` the activation's
    format (None for the output layer); ``wide``: an int64 accumulator."""

    weights: np.ndarray
    bias: np.ndarray
    weight_fraction: np.ndarray
    input_fraction: int
    activation: str | None
    output_fraction: int | None
    wide: bool = False

    @property
    def accumulator_fraction(self) -> np.ndarray:
        return self.weight_fraction + self.input_fraction


def _fraction_for(bound: Any, limit: int = INT16_MAX) -> np.ndarray:
    """The most fraction bits (elementwise) with which values up to ``bound`` fit within +-``limit``."""
    bound = np.maximum(np.asarray(bound, dtype=np.float64), 1e-30)
    return np.minimum(np.floor(np.log2(limit / bound)), MAX_FRACTION).astype(np.int64)


def _shift_round(value: np.ndarray, shift: Any) -> np.ndarray:
    """value / 2^shift rounded half up (arithmetic shifts), shift >= 0 (elementwise)."""
    shift = np.asarray(shift, dtype=np.int64)
    return (value + ((np.int64(1) << shift) >> 1)) >> shift


def tanh_q(accumulator: np.ndarray, fraction: Any) -> np.ndarray:
    """tanh of accumulators in Q``fraction`` (per column, >= 13), in Q14, as the C's ``tanh_q`` computes it."""
    acc = np.asarray(accumulator, dtype=np.int64)
    u = _shift_round(np.abs(acc), np.asarray(fraction) - TANH_ARGUMENT_FRACTION)  # the magnitude in Q13
    index = u >> (TANH_ARGUMENT_FRACTION - TANH_STEP_BITS)
    part = u & ((1 << (TANH_ARGUMENT_FRACTION - TANH_STEP_BITS)) - 1)
    inside = index < TANH_ENTRIES
    i = np.minimum(index, TANH_ENTRIES - 1)
    low, high = TANH_TABLE[i], TANH_TABLE[i + 1]
    value = low + (((high - low) * part) >> (TANH_ARGUMENT_FRACTION - TANH_STEP_BITS))
    value = np.where(inside, value, 1 << TANH_FRACTION)
    return np.where(acc < 0, -value, value)


class FixedPointNetwork:
    """The quantised actor: ``forward(normalised)`` gives the output layer's values (before the squash) in
    float32, computed in integers exactly as the exported C does."""

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray]], activation: str, clip_obs: float,
                 calibration_seed: int = 0) -> None:  # fmt: skip
        if activation not in ("Tanh", "ReLU"):
            raise ValueError(f"the fixed-point export has Tanh and ReLU hidden layers, got {activation!r}")
        self.input_fraction = INPUT_FRACTION
        self.clip_obs = float(clip_obs)
        if not 0 < self.clip_obs * 2**INPUT_FRACTION <= 2**30:
            raise ValueError(f"clip_obs = {clip_obs} does not fit the input format Q{INPUT_FRACTION} (0 < clip_obs "
                             "<= 65536)")  # fmt: skip
        rng = np.random.default_rng(calibration_seed)
        probe = np.clip(rng.standard_normal((CALIBRATION_SAMPLES, layers[0][0].shape[1])), -clip_obs, clip_obs)
        fraction, bound = self.input_fraction, self.clip_obs  # the input's range: the normaliser's clip
        self.layers: list[QuantizedLayer] = []
        for k, (w, b) in enumerate(layers):
            w, b = np.asarray(w, np.float64), np.asarray(b, np.float64)
            last = k == len(layers) - 1
            # worst case of each accumulator: every input at the bound of its format, all products of one sign
            worst = np.abs(w).sum(axis=1) * bound + np.abs(b)
            int16_fraction = _fraction_for(np.abs(w).max(axis=1))
            accumulator_limited = np.floor(np.log2(INT32_LIMIT / np.maximum(worst, 1e-30))).astype(np.int64) - fraction
            weight_fraction = np.minimum(int16_fraction, accumulator_limited)
            wide = bool(np.any(weight_fraction < np.minimum(WIDE_BELOW, int16_fraction)))  # int32 costs precision
            if wide:
                weight_fraction = int16_fraction
            qw = np.round(w * np.exp2(weight_fraction)[:, None]).astype(np.int64)
            qb = np.round(b * np.exp2(weight_fraction + fraction)).astype(np.int64)
            if np.abs(qw).max() > INT16_MAX:
                raise ValueError(f"layer {k}: the weights do not fit int16")
            probe = probe @ w.T + b
            act: str | None
            out_fraction: int | None
            if last:
                act, out_fraction, out_bound = None, None, 0.0
            elif activation == "Tanh":
                act, out_fraction, out_bound = "tanh", TANH_FRACTION, 1.0
                probe = np.tanh(probe)
            else:
                act = "relu"
                probe = np.maximum(probe, 0.0)
                out_fraction = min(int(_fraction_for(RELU_MARGIN * max(float(probe.max()), 1e-3))), 15)
                out_bound = INT16_MAX / 2**out_fraction
            floor = TANH_ARGUMENT_FRACTION if act == "tanh" else (out_fraction or 0)
            if act is not None and int(np.min(weight_fraction + fraction)) < floor:
                raise ValueError(f"layer {k}: its accumulator's format Q{int(np.min(weight_fraction + fraction))} is "
                                 f"coarser than its activation's Q{floor}: the weights are too large for the "
                                 "fixed-point export")  # fmt: skip
            self.layers.append(QuantizedLayer(qw, qb, weight_fraction, fraction, act, out_fraction, wide))
            if out_fraction is not None:
                fraction, bound = out_fraction, out_bound

    def quantize_input(self, normalised: np.ndarray) -> np.ndarray:
        """The normalised observation(s) in the input format (int32): float32 x * 2^f, truncated (the C folds
        2^f into 1/std; the truncation's bias, under 6e-5 of a standard deviation, costs less than a rounding's
        float addition per input)."""
        x = np.asarray(normalised, dtype=np.float32) * np.float32(2**self.input_fraction)
        return np.trunc(x).astype(np.int64)

    def forward(self, normalised: np.ndarray) -> np.ndarray:
        """The output layer's values (N, n_out) in float32 for normalised observations (N, d) (clipped already)."""
        x = self.quantize_input(normalised)
        for layer in self.layers:
            acc = x @ layer.weights.T + layer.bias
            if not layer.wide and np.abs(acc).max(initial=0) > INT32_LIMIT:  # the formats were chosen against it
                raise AssertionError("accumulator overflow")
            if layer.activation == "tanh":
                x = tanh_q(acc, layer.accumulator_fraction)
            elif layer.activation == "relu":
                assert layer.output_fraction is not None
                x = np.minimum(_shift_round(np.maximum(acc, 0), layer.accumulator_fraction - layer.output_fraction),
                               INT16_MAX)  # fmt: skip
            else:
                scale = np.exp2(-layer.accumulator_fraction.astype(np.float64)).astype(np.float32)
                return (acc.astype(np.float32) * scale).astype(np.float32)
        raise AssertionError("no output layer")

    # The C ----------------------------------------------------------------------------------------------------
    def c_source(self) -> str:
        """The constants and functions of the network in C: ``fixed_network(const float *a, float *out)`` maps the
        normalised observation (floats) to the output layer's values (floats)."""
        parts = [_tanh_c() if any(layer.activation == "tanh" for layer in self.layers) else ""]
        widest = max(max(layer.weights.shape) for layer in self.layers)
        calls = []
        for k, layer in enumerate(self.layers):
            n_out, n_in = layer.weights.shape
            blocked = layer.activation is not None and n_out % BLOCK == 0
            weights = _interleave(layer.weights) if blocked else layer.weights.ravel()
            acc_type = "int64_t" if layer.wide else "int32_t"
            parts.append(_int_array(f"QW{k}", weights, "int16_t") + _int_array(f"QB{k}", layer.bias, acc_type))
            src, dst = ("qa", "qb") if k % 2 == 0 else ("qb", "qa")
            src = "qin" if k == 0 else src
            if layer.activation is None:
                scales = np.exp2(-layer.accumulator_fraction.astype(np.float64))
                literals = ", ".join(f"{float(v)!r}f" for v in scales)
                parts.append(f"static const float QF{k}[{n_out}] = {{{literals}}};\n")
                calls.append(f"""    for (i = 0; i < {n_out}; ++i) {{
        const int16_t *w = QW{k} + i * {n_in};
        {acc_type} acc = QB{k}[i];
        for (j = 0; j < {n_in}; ++j) acc += ({acc_type})w[j] * {src}[j];
        out[i] = (float)acc * QF{k}[i];
    }}""")
                continue
            target = TANH_ARGUMENT_FRACTION if layer.activation == "tanh" else int(layer.output_fraction or 0)
            shifts = layer.accumulator_fraction - target
            parts.append(_int_array(f"QS{k}", shifts, "uint8_t"))
            function = "tanh_q" if layer.activation == "tanh" else "relu_q"
            if layer.wide:  # down to the activation's argument format in int64, then the int32 function
                store = (f"{function}((int32_t)((acc[m] + ((int64_t)1 << QS{k}[i + m] >> 1)) >> QS{k}[i + m]), 0)")
            else:
                store = f"{function}(acc[m], QS{k}[i + m])"
            if blocked:
                accumulate = "\n".join(f"            acc[{m}] += ({acc_type})w[{m}] * x;" for m in range(BLOCK))
                calls.append(f"""    for (i = 0; i < {n_out}; i += {BLOCK}) {{ /* eight outputs a pass */
        const int16_t *w = QW{k} + i * {n_in};
        {acc_type} acc[{BLOCK}];
        int m;
        for (m = 0; m < {BLOCK}; ++m) acc[m] = QB{k}[i + m];
        for (j = 0; j < {n_in}; ++j, w += {BLOCK}) {{
            {acc_type} x = {src}[j];
{accumulate}
        }}
        for (m = 0; m < {BLOCK}; ++m) {dst}[i + m] = {store};
    }}""")
            else:
                calls.append(f"""    for (i = 0; i < {n_out}; ++i) {{
        const int16_t *w = QW{k} + i * {n_in};
        {acc_type} acc[1];
        int m = 0;
        acc[0] = QB{k}[i];
        for (j = 0; j < {n_in}; ++j) acc[0] += ({acc_type})w[j] * {src}[j];
        {dst}[i + m] = {store};
    }}""")
        relu = ("static int16_t relu_q(int32_t acc, int shift)\n{\n    if (acc <= 0) return 0;\n"
                "    acc = (acc + ((1 << shift) >> 1)) >> shift; /* rounded */\n"
                "    return (int16_t)(acc > 32767 ? 32767 : acc);\n}\n\n"
                if any(layer.activation == "relu" for layer in self.layers) else "")  # fmt: skip
        n_in = self.layers[0].weights.shape[1]
        body = "\n".join(calls)
        return f"""{"".join(parts)}{relu}/* the network in integers (wmr_gym.export.quantize): the normalised
   observation a (floats, clipped) times 2^{self.input_fraction}, to the output layer's values (floats) */
static void fixed_network(const float *a, float *out)
{{
    int32_t qin[{n_in}];
    int16_t qa[{widest}], qb[{widest}];
    int i, j;
    for (i = 0; i < {n_in}; ++i) qin[i] = (int32_t)a[i]; /* Q{self.input_fraction}, truncated */
{body}
}}

"""


def _interleave(weights: np.ndarray) -> np.ndarray:
    """(out, in) weights in the blocked order: for each block of eight outputs, for each input, the eight."""
    n_out, n_in = weights.shape
    return weights.reshape(n_out // BLOCK, BLOCK, n_in).transpose(0, 2, 1).ravel()


def _int_array(name: str, values: np.ndarray, ctype: str) -> str:
    flat = [str(int(v)) for v in np.asarray(values).ravel()]
    body = ",\n    ".join(", ".join(flat[i : i + 16]) for i in range(0, len(flat), 16))
    return f"static const {ctype} {name}[{len(flat)}] = {{\n    {body}\n}};\n"


def _tanh_c() -> str:
    table = _int_array("TANH_Q14", TANH_TABLE, "int16_t")
    step = TANH_ARGUMENT_FRACTION - TANH_STEP_BITS
    return f"""{table}/* tanh of an accumulator (its format minus Q14 in shift) in Q14: the table, interpolated */
static int16_t tanh_q(int32_t acc, int shift)
{{
    uint32_t u = acc < 0 ? (uint32_t)(-acc) : (uint32_t)acc;
    uint32_t index, part;
    int32_t value;
    u = (u + ((1u << shift) >> 1)) >> shift; /* to Q13, rounded: a floor would bias every unit */
    index = u >> {step};
    part = u & {(1 << step) - 1}u;
    if (index >= {TANH_ENTRIES}u)
        value = {1 << TANH_FRACTION};
    else
        value = TANH_Q14[index] + (((int32_t)(TANH_Q14[index + 1] - TANH_Q14[index]) * (int32_t)part) >> {step});
    return (int16_t)(acc < 0 ? -value : value);
}}

"""


__all__ = ["FixedPointNetwork", "QuantizedLayer", "TANH_TABLE", "tanh_q"]
