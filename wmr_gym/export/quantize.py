"""A trained actor in integer arithmetic: int16 weights and activations, int32 accumulators, tanh by a table with
linear interpolation; the C of ``python -m wmr_gym.export RUN --fixed-point`` and its bit-exact NumPy twin.

The formats are chosen per layer, in powers of two (``Q<f>``: value * 2^f in an integer):

* the input: the normalised observation (clipped to +-``clip_obs``, 10) in an int32, Q14 (in int16 at Q11 its
  rounding was most of the error), or coarser, down to Q11, where that gives the first layer's weights more bits
  (see below): the observation is scaled by 1/std times 2^14 in float (one multiplication), and the mean is
  subtracted, the clip applied and the format reached by a rounded shift in integers;
* a layer's weights in int16, each output row with as many fraction bits as both int16 and the accumulator allow:
  the accumulator, sum_j W_ij x_j + b_i, is an int32 whose worst case (every input at its format's bound, every
  product of one sign) is checked to fit, so it can never overflow, whatever the observation; where that would
  leave a row fewer than 12 fraction bits, the layer's accumulators are int64 instead; the first layer takes its
  input in a coarser format where that gives its rows more bits (Q13 to Q11: the finest that gives every row 13
  bits, else 12), and only where even Q11 does not give 12 are its accumulators int64
  (one SMLAL per product, and 8 accumulators in 16 registers: about 3,500 more instructions for a 15-64 layer);
* tanh's output in Q14 (+-1 with a bit of headroom for the next accumulator); tanh itself by a table of 1,025 Q14
  values over [-8, 8] in steps of 1/64, interpolated linearly on the argument in Q14 (error below 1.3e-4), held at
  +-1 beyond; the argument's rounding to Q14 is folded into the C's biases (half a unit of Q14 added: an arithmetic
  shift then rounds half up), so the C's tanh is a shift, a saturation and one interpolation;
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
TANH_HALF = 8 << TANH_STEP_BITS  # [0, 8) in steps of 1/64: 512 intervals a side
TANH_TABLE = np.round(np.tanh(np.arange(-TANH_HALF, TANH_HALF + 1) / 2**TANH_STEP_BITS)
                      * 2**TANH_FRACTION).astype(np.int64)  # [-8, 8]: 1,025 values, TANH_TABLE[TANH_HALF] = tanh(0)
TANH_ARGUMENT_LIMIT = TANH_HALF << (TANH_ARGUMENT_FRACTION - TANH_STEP_BITS)  # 8 in Q14: the argument's saturation
RELU_MARGIN = 1.0
WIDE_BELOW = 12  # weight fraction bits below which a layer's accumulator is an int64 instead (SMLAL, not MLA)
CALIBRATION_SAMPLES = 4096
BLOCK = 8  # outputs per pass in the hidden layers
MAX_FRACTION = 24  # a row of tiny weights gets no more than this
OBSERVATION_FRACTION = 14  # the normalised observation's format as converted from float: Q14 in an int32
MIN_INPUT_FRACTION = 11  # the coarsest input format tried before an int64 first layer (int16's at clip 10)
# the first layer's rows get this many weight fraction bits where a coarser input allows it: its weights' rounding,
# not the input's, dominated the closed loop's error (the envelope student out of distribution: 1.23 mm at 12 bits
# and Q13, 0.13 mm at 13 bits and Q12; benchmarks/fixed_point_loops.py)
FIRST_LAYER_BITS = 13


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


def _layer_formats(w: np.ndarray, b: np.ndarray, fraction: int, bound: float,
                   wide_below: int = WIDE_BELOW) -> tuple[np.ndarray, bool]:  # fmt: skip
    """(each row's weight fraction bits, whether the layer needs int64 accumulators: an int32 one would leave a row
    fewer than ``wide_below`` bits, or fewer than int16 holds) for a layer whose input is in Q``fraction`` and within
    +-``bound``."""
    # worst case of each accumulator: every input at the bound of its format, all products of one sign (and the
    # rounding's half unit of Q14 that the C adds to a tanh layer's bias)
    worst = np.abs(w).sum(axis=1) * bound + np.abs(b) + 2.0 ** -(TANH_ARGUMENT_FRACTION + 1)
    int16_fraction = _fraction_for(np.abs(w).max(axis=1))
    accumulator_limited = np.floor(np.log2(INT32_LIMIT / np.maximum(worst, 1e-30))).astype(np.int64) - fraction
    weight_fraction = np.minimum(int16_fraction, accumulator_limited)
    wide = bool(np.any(weight_fraction < np.minimum(wide_below, int16_fraction)))  # int32 costs precision
    return (int16_fraction if wide else weight_fraction), wide


def _shift_round(value: np.ndarray, shift: Any) -> np.ndarray:
    """value / 2^shift rounded half up (arithmetic shifts), shift >= 0 (elementwise)."""
    shift = np.asarray(shift, dtype=np.int64)
    return (value + ((np.int64(1) << shift) >> 1)) >> shift


def tanh_q(accumulator: np.ndarray, fraction: Any) -> np.ndarray:
    """tanh of accumulators in Q``fraction`` (per column, >= 14), in Q14, as the C computes it: rounded to Q14
    (half up; the C has the half unit in its biases), held within +-8, interpolated in the table."""
    acc = np.asarray(accumulator, dtype=np.int64)
    u = _shift_round(acc, np.asarray(fraction) - TANH_ARGUMENT_FRACTION)  # the argument in Q14
    u = np.clip(u, -TANH_ARGUMENT_LIMIT, TANH_ARGUMENT_LIMIT - 1)
    step = TANH_ARGUMENT_FRACTION - TANH_STEP_BITS
    index = (u >> step) + TANH_HALF  # floor: the interval below u, on either side of 0
    part = u & ((1 << step) - 1)
    low, high = TANH_TABLE[index], TANH_TABLE[index + 1]
    return low + (((high - low) * part + (1 << (step - 1))) >> step)  # rounded: a floor would bias every unit


class FixedPointNetwork:
    """The quantised actor: ``forward(normalised)`` gives the output layer's values (before the squash) in
    float32, computed in integers exactly as the exported C does."""

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray]], activation: str, clip_obs: float,
                 calibration_seed: int = 0, mean: np.ndarray | None = None,
                 inv_std: np.ndarray | None = None) -> None:  # fmt: skip
        """``layers``: (weights (out, in), bias (out,)) in float; ``activation``: "Tanh" or "ReLU"; ``clip_obs``
        the normaliser's clip (standard deviations); ``mean`` and ``inv_std`` (in,): the normaliser's, which the C's
        input stage applies to the observation it is given (none: the observation is normalised already)."""
        if activation not in ("Tanh", "ReLU"):
            raise ValueError(f"the fixed-point export has Tanh and ReLU hidden layers, got {activation!r}")
        self.clip_obs = float(clip_obs)
        if not 0 < self.clip_obs * 2**OBSERVATION_FRACTION <= 2**30:
            raise ValueError(f"clip_obs = {clip_obs} does not fit the input format Q{OBSERVATION_FRACTION} (0 < "
                             "clip_obs <= 65536)")  # fmt: skip
        n_in = layers[0][0].shape[1]
        self._input_stage(np.zeros(n_in) if mean is None else mean, np.ones(n_in) if inv_std is None else inv_std)
        # the first layer's input format: the finest that gives its rows FIRST_LAYER_BITS fraction bits (or as many
        # as int16 holds) in an int32 accumulator, else the finest that gives them WIDE_BELOW, else Q14 and int64
        w0, b0 = (np.asarray(v, np.float64) for v in layers[0])
        fraction = next((f for bits in (FIRST_LAYER_BITS, WIDE_BELOW)
                         for f in range(OBSERVATION_FRACTION, MIN_INPUT_FRACTION - 1, -1)
                         if not _layer_formats(w0, b0, f, self.clip_obs, bits)[1]), OBSERVATION_FRACTION)  # fmt: skip
        self._quantize_layers(layers, activation, fraction, calibration_seed)
        if fraction != OBSERVATION_FRACTION and any(layer.wide for layer in self.layers[1:]):
            # the network has int64 accumulators anyway (SAC's 128-wide layers): the coarser input would save a
            # small share of its cost for a larger error (SAC's actions 1.8e-3 off Python's at Q12, 1.1e-3 at Q14)
            self._quantize_layers(layers, activation, OBSERVATION_FRACTION, calibration_seed)

    def _quantize_layers(self, layers: list[tuple[np.ndarray, np.ndarray]], activation: str, input_fraction: int,
                         calibration_seed: int) -> None:  # fmt: skip
        """Every layer's formats and integers, for the input in Q``input_fraction``."""
        self.input_fraction = input_fraction
        rng = np.random.default_rng(calibration_seed)
        probe = np.clip(rng.standard_normal((CALIBRATION_SAMPLES, layers[0][0].shape[1])), -self.clip_obs,
                        self.clip_obs)  # fmt: skip
        fraction, bound = self.input_fraction, self.clip_obs  # the input's range: the normaliser's clip
        self.layers: list[QuantizedLayer] = []
        for k, (w, b) in enumerate(layers):
            w, b = np.asarray(w, np.float64), np.asarray(b, np.float64)
            last = k == len(layers) - 1
            weight_fraction, wide = _layer_formats(w, b, fraction, bound)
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

    def _input_stage(self, mean: np.ndarray, inv_std: np.ndarray) -> None:
        """The constants of the C's input stage: the scale 2^14 / std (float32), the mean in Q14 standard
        deviations (int32), the clip in Q14, and float32 bounds around mean +- clip that keep the float-to-int
        conversion in range (rounded outwards, so that the integer clip alone decides)."""
        mean, inv_std = np.asarray(mean, np.float64), np.asarray(inv_std, np.float64)
        scale = inv_std * 2.0**OBSERVATION_FRACTION
        self.obs_scale = scale.astype(np.float32)
        self.obs_mean_q = np.round(mean * scale).astype(np.int64)
        self.clip_q = int(np.floor(self.clip_obs * 2**OBSERVATION_FRACTION))
        high, low = self.obs_mean_q + self.clip_q + 1.0, self.obs_mean_q - self.clip_q - 1.0
        too_far = np.flatnonzero(np.maximum(np.abs(high), np.abs(low)) >= 2.0**30)
        if too_far.size:
            raise ValueError(f"the normaliser's mean / std of input {int(too_far[0])} "
                             f"({float(mean[too_far[0]] * inv_std[too_far[0]]):.3g}) does not fit the fixed-point "
                             "input stage (|mean / std| + clip_obs < 65536)")  # fmt: skip
        high32, low32 = high.astype(np.float32), low.astype(np.float32)
        self.obs_high = np.where(high32 < high, np.nextafter(high32, np.float32(np.inf)), high32).astype(np.float32)
        self.obs_low = np.where(low32 > low, np.nextafter(low32, np.float32(-np.inf)), low32).astype(np.float32)

    def quantize_input(self, normalised: np.ndarray) -> np.ndarray:
        """Normalised observation(s), clipped, in the input format (int32): float32 x * 2^14, truncated (the
        truncation's bias, under 6e-5 of a standard deviation, costs less than a rounding's float addition per
        input), then to the input format by a rounded shift."""
        x = np.asarray(normalised, dtype=np.float32) * np.float32(2**OBSERVATION_FRACTION)
        return self._to_input_format(np.trunc(x).astype(np.int64))

    def quantize_observation(self, observation: np.ndarray) -> np.ndarray:
        """Observation(s) as the agent sees them, not normalised, in the input format, as the C's input stage
        computes them: x * 2^14 / std in float32, held within the float bounds (a NaN goes to the bound of its
        sign, as the C's clampf), truncated, the mean subtracted and the clip applied in integers."""
        t = np.asarray(observation, dtype=np.float32) * self.obs_scale
        held = np.where(np.isnan(t), np.where(np.signbit(t), self.obs_low, self.obs_high),
                        np.clip(t, self.obs_low, self.obs_high))  # fmt: skip
        q = np.clip(np.trunc(held).astype(np.int64) - self.obs_mean_q, -self.clip_q, self.clip_q)
        return self._to_input_format(q)

    def _to_input_format(self, q14: np.ndarray) -> np.ndarray:
        return _shift_round(q14, OBSERVATION_FRACTION - self.input_fraction)  # a shift of 0 leaves it as it is

    def forward(self, normalised: np.ndarray) -> np.ndarray:
        """The output layer's values (N, n_out) in float32 for normalised observations (N, d) (clipped already)."""
        return self.forward_quantized(self.quantize_input(normalised))

    def forward_observation(self, observation: np.ndarray) -> np.ndarray:
        """The output layer's values (N, n_out) in float32 for the agent's observations (N, d), not normalised:
        what the C's ``fixed_network`` gives, bit for bit."""
        return self.forward_quantized(self.quantize_observation(observation))

    def forward_quantized(self, x: np.ndarray) -> np.ndarray:
        """The output layer's values (N, n_out) in float32 for inputs already in the input format (int)."""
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
        """The constants and functions of the network in C: ``fixed_network(const float *view, float *out)`` maps
        the agent's observation (floats, not normalised: the input stage normalises it) to the output layer's values
        (floats)."""
        from wmr_gym.export.common import float_array

        parts = [_tanh_c() if any(layer.activation == "tanh" for layer in self.layers) else ""]
        parts.append(float_array("OBS_SCALE", self.obs_scale) + float_array("OBS_LOW", self.obs_low)
                     + float_array("OBS_HIGH", self.obs_high) + _int_array("OBS_MEAN_Q", self.obs_mean_q, "int32_t"))
        widest = max(max(layer.weights.shape) for layer in self.layers)
        calls = []
        for k, layer in enumerate(self.layers):
            n_out, n_in = layer.weights.shape
            blocked = layer.activation is not None and n_out % BLOCK == 0
            # the output layer (two units) in one pass, its weights by input: each input loaded once
            weights = (_interleave(layer.weights) if blocked
                       else layer.weights.T.ravel() if layer.activation is None else layer.weights.ravel())  # fmt: skip
            acc_type = "int64_t" if layer.wide else "int32_t"
            bias = layer.bias
            if layer.activation == "tanh":  # the argument's rounding to Q14, half a unit, in the bias
                bias = bias + ((np.int64(1) << (layer.accumulator_fraction - TANH_ARGUMENT_FRACTION)) >> 1)
            parts.append(_int_array(f"QW{k}", weights, "int16_t") + _int_array(f"QB{k}", bias, acc_type))
            src, dst = ("qa", "qb") if k % 2 == 0 else ("qb", "qa")
            src = "qin" if k == 0 else src
            if layer.activation is None:
                scales = np.exp2(-layer.accumulator_fraction.astype(np.float64))
                literals = ", ".join(f"{float(v)!r}f" for v in scales)
                parts.append(f"static const float QF{k}[{n_out}] = {{{literals}}};\n")
                accumulate = "\n".join(f"            acc[{m}] += ({acc_type})w[{m}] * x;" for m in range(n_out))
                calls.append(f"""    {{ /* the output layer: every unit in one pass over the inputs */
        const int16_t *w = QW{k};
        {acc_type} acc[{n_out}];
        for (i = 0; i < {n_out}; ++i) acc[i] = QB{k}[i];
        for (j = 0; j < {n_in}; ++j, w += {n_out}) {{
            {acc_type} x = {src}[j];
{accumulate}
        }}
        for (i = 0; i < {n_out}; ++i) out[i] = (float)acc[i] * QF{k}[i];
    }}""")
                continue
            target = TANH_ARGUMENT_FRACTION if layer.activation == "tanh" else int(layer.output_fraction or 0)
            shifts = layer.accumulator_fraction - target
            parts.append(_int_array(f"QS{k}", shifts, "uint8_t"))
            function = "tanh_q" if layer.activation == "tanh" else "relu_q"
            if layer.wide and function == "tanh_q":  # down to tanh's argument format in int64 (rounded by the bias)
                store = f"tanh_q((int32_t)(acc[m] >> QS{k}[i + m]), 0)"
            elif layer.wide:  # down to the activation's format in int64, then the int32 function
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
        shift = OBSERVATION_FRACTION - self.input_fraction
        to_format = (f"\n        qin[i] = (q + {1 << (shift - 1)}) >> {shift}; /* to Q{self.input_fraction}, rounded */"
                     if shift else "\n        qin[i] = q;")  # fmt: skip
        q = f"Q{OBSERVATION_FRACTION} (1/std in float, the mean and clip in integers), then Q{self.input_fraction}"
        return f"""{"".join(parts)}{relu}/* the network in integers (wmr_gym.export.quantize): the agent's observation
   (floats), normalised into {q}, to the output layer's values (floats) */
static void fixed_network(const float *view, float *out)
{{
    int32_t qin[{n_in}];
    int16_t qa[{widest}], qb[{widest}];
    int i, j;
    for (i = 0; i < {n_in}; ++i) {{
        int32_t q = (int32_t)clampf(view[i] * OBS_SCALE[i], OBS_LOW[i], OBS_HIGH[i]) - OBS_MEAN_Q[i];
        q = q < -{self.clip_q} ? -{self.clip_q} : (q > {self.clip_q} ? {self.clip_q} : q);{to_format}
    }}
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
    limit = TANH_ARGUMENT_LIMIT
    header = "#if defined(__ARM_FEATURE_SAT)\n#include <arm_acle.h> /* __ssat: one instruction */\n#endif\n"
    return f"""{header}{table}/* tanh in Q14 of an accumulator in Q(14 + shift), its rounding's half unit in the bias
   already: the argument in Q14 (an arithmetic shift, so rounded half up), held within +-8, the table interpolated
   (the interval below it: a floor on either side of 0), rounded: a floor would bias every unit by half a step */
static inline int16_t tanh_q(int32_t acc, int shift)
{{
    int32_t u = acc >> shift;
    const int16_t *t;
#if defined(__ARM_FEATURE_SAT) /* gcc does not find the SSAT of the clamp below once this is inlined */
    u = __ssat(u, {TANH_ARGUMENT_LIMIT.bit_length()});
#else
    u = u < -{limit} ? -{limit} : (u > {limit - 1} ? {limit - 1} : u);
#endif
    t = TANH_Q14 + {TANH_HALF} + (u >> {step});
    return (int16_t)(t[0] + (((int32_t)(t[1] - t[0]) * (u & {(1 << step) - 1}) + {1 << (step - 1)}) >> {step}));
}}

"""


__all__ = ["FixedPointNetwork", "QuantizedLayer", "TANH_TABLE", "tanh_q"]
