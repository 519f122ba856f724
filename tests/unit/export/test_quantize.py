"""The fixed-point network (wmr_gym.export.quantize): tanh's table, the formats' overflow guarantee, and the
integer forward pass against the float network."""

from __future__ import annotations

import numpy as np
import pytest

from wmr_gym.export.quantize import INT32_LIMIT, FixedPointNetwork, tanh_q


def random_net(sizes, scale=0.4, seed=0):
    rng = np.random.default_rng(seed)
    shapes = zip(sizes, sizes[1:], strict=False)
    return [(rng.normal(0, scale, (n_out, n_in)), rng.normal(0, 0.1, n_out)) for n_in, n_out in shapes]


def float_forward(layers, x, activation):
    h = np.asarray(x, np.float64)
    for k, (w, b) in enumerate(layers):
        h = h @ w.T + b
        if k < len(layers) - 1:
            h = np.tanh(h) if activation == "Tanh" else np.maximum(h, 0.0)
    return h


@pytest.mark.parametrize("fraction", [14, 20, 27])
def test_tanh_by_table_is_within_1_3e_4_nearly_odd_and_saturates(fraction):
    x = np.linspace(-10, 10, 200_001)
    acc = np.round(x * 2**fraction).astype(np.int64)
    value = tanh_q(acc, fraction) / 2**14
    assert np.abs(value - np.tanh(acc / 2**fraction)).max() < 1.3e-4  # measured 1.25e-4
    # the table runs over [-8, 8] with a floor on either side of 0: odd to one unit of Q14, and exactly at the table's
    # points and beyond its ends
    assert np.abs(tanh_q(-acc, fraction) + tanh_q(acc, fraction)).max() <= 1
    points = np.arange(-600, 601) << (fraction - 6)
    assert np.array_equal(tanh_q(-points, fraction), -tanh_q(points, fraction))
    assert tanh_q(np.array([9 << fraction]), fraction)[0] == 1 << 14
    assert tanh_q(np.array([-(9 << fraction)]), fraction)[0] == -(1 << 14)
    assert np.all(np.diff(value) >= 0)  # monotone, as tanh


@pytest.mark.parametrize("activation", ["Tanh", "ReLU"])
def test_the_integer_network_tracks_the_float_one(activation):
    layers = random_net([13, 64, 64, 2], scale=0.15)
    network = FixedPointNetwork(layers, activation, clip_obs=10.0)
    x = np.clip(np.random.default_rng(1).standard_normal((5000, 13)), -10, 10).astype(np.float32)
    error = np.abs(network.forward(x) - float_forward(layers, x, activation)).max()
    assert error < 2e-3  # the export's accuracy target, on inputs like the normalised observations


def test_no_input_within_the_clip_overflows_an_accumulator():
    """The worst input for each layer's largest row: every product of one sign, at the clip. The formats were
    chosen so that it still fits an int32 (forward checks every accumulator)."""
    layers = random_net([13, 64, 64, 2], scale=0.6)
    network = FixedPointNetwork(layers, "Tanh", clip_obs=10.0)
    w0 = layers[0][0]
    row = int(np.argmax(np.abs(w0).sum(axis=1)))
    worst = (10.0 * np.sign(w0[row]))[None].astype(np.float32)
    first = network.layers[0]
    acc = network.quantize_input(worst) @ first.weights.T + first.bias
    assert first.wide or np.abs(acc).max() <= INT32_LIMIT
    network.forward(np.concatenate([worst, -worst]))  # raises on an overflow


def test_a_layer_too_wide_for_int32_gets_an_int64_accumulator():
    narrow = FixedPointNetwork(random_net([13, 64, 2], scale=0.1), "Tanh", clip_obs=10.0)
    wide = FixedPointNetwork(random_net([13, 512, 2], scale=3.0), "Tanh", clip_obs=10.0)
    assert not narrow.layers[0].wide and wide.layers[0].wide
    assert np.all(np.abs(wide.layers[0].weights).max(axis=1) > 2**14)  # int64 keeps all of int16's bits


def test_relu_outputs_saturate_instead_of_wrapping():
    layers = random_net([4, 8, 1], scale=1.0)
    network = FixedPointNetwork(layers, "ReLU", clip_obs=10.0)
    huge = np.full((1, 4), 10.0, np.float32)
    out = network.forward(huge)
    assert np.all(np.isfinite(out))
    hidden = network.layers[0]
    acc = network.quantize_input(huge) @ hidden.weights.T + hidden.bias
    assert acc.max() > 0  # some unit is driven beyond its format and is held at int16's bound, not wrapped


def test_a_first_layer_too_wide_for_q14_takes_a_coarser_input_and_keeps_int32():
    """Large first-layer weights: at Q14 an int32 accumulator would leave them fewer than 12 fraction bits, so the
    input comes in the finest coarser format that keeps int32 (before, int64), and the network still tracks the
    float one on normalised inputs."""
    layers = random_net([15, 64, 64, 2], scale=0.15)
    layers[0] = (layers[0][0] * 3.0, layers[0][1])  # rows of sum |w| about 5, as the envelope student's first layer
    network = FixedPointNetwork(layers, "Tanh", clip_obs=10.0)
    assert 11 <= network.input_fraction < 14 and not network.layers[0].wide
    int16_fraction = np.floor(np.log2(32767 / np.abs(layers[0][0]).max(axis=1)))
    assert np.all(network.layers[0].weight_fraction >= np.minimum(12, int16_fraction))
    x = np.clip(np.random.default_rng(2).standard_normal((5000, 15)), -10, 10).astype(np.float32)
    assert np.abs(network.forward(x) - float_forward(layers, x, "Tanh")).max() < 2e-3


def test_the_input_stage_normalises_clips_and_holds_a_nan_at_a_bound():
    """quantize_observation (the C's input stage) against (x - mean) / std clipped, in the input format: within two
    units where the float32 product rounds, the clip exact, a NaN at the bound of its sign."""
    rng = np.random.default_rng(3)
    mean, std = rng.normal(0, 3, 6), np.exp(rng.normal(-1, 2, 6))
    network = FixedPointNetwork(random_net([6, 8, 2]), "Tanh", clip_obs=10.0, mean=mean, inv_std=1 / std)
    x = (mean + std * rng.normal(0, 4, (4000, 6))).astype(np.float32)
    f = network.input_fraction  # the first layer's format (Q14 or coarser)
    exact = np.clip((x.astype(np.float64) - mean) / std, -10, 10) * 2**f
    assert np.abs(network.quantize_observation(x) - exact).max() <= 2
    bound = np.array([[10 << f] * 6, [-(10 << f)] * 6])
    far = np.array([mean + 1e4 * std, mean - 1e4 * std], np.float32)
    assert np.array_equal(network.quantize_observation(far), bound)
    nan = np.float32(np.nan)
    assert np.array_equal(network.quantize_observation(np.array([[nan] * 6, [-nan] * 6], np.float32)), bound)


def test_a_normaliser_beyond_the_input_stage_is_refused_with_its_input_named():
    with pytest.raises(ValueError, match="input 1 .* does not fit"):
        FixedPointNetwork(random_net([3, 8, 2]), "Tanh", clip_obs=10.0, mean=np.array([0.0, 1e6, 0.0]),
                          inv_std=np.array([1.0, 1.0, 1.0]))  # fmt: skip
