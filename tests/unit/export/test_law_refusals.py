"""The export writes a law's C only where the law brings it: a registry entry that has no C, claims a C law the
export does not have, or claims one its controller is not an instance of is refused in one line naming it (before,
an entry with ``c_law="kanayama"`` on another class made ``generate_c`` write Kanayama's C with default gains, and
``generate_fixed_c`` fail with an AttributeError)."""

from __future__ import annotations

import numpy as np
import pytest

from wmr_gym.controllers import KanayamaController, TrackingController
from wmr_gym.controllers.registry import ControllerEntry, register_controller, unregister_controller
from wmr_gym.export import generate_c
from wmr_gym.export.c_fixed import generate_fixed_c
from wmr_gym.rl.policies import load_policy


class ProportionalLaw(TrackingController):
    """A toy law: the feedforward plus a proportional pull on x_e and y_e."""

    def __init__(self, k: float = 2.0) -> None:
        self.k = k

    def command(self, error, v_r, w_r):
        e = np.asarray(error, dtype=np.float64)
        return np.stack([np.asarray(v_r) * np.cos(e[..., 2]) + self.k * e[..., 0],
                         np.asarray(w_r) + self.k * e[..., 1]], axis=-1)  # fmt: skip


class SlowKanayama(KanayamaController):
    """Kanayama's law with other gains, registered with float C only."""

    def __init__(self) -> None:
        super().__init__(kx=0.5, ky=8.0, ktheta=4.0)


@pytest.fixture
def registered():
    entries = [
        ControllerEntry("toy_p_no_c", ProportionalLaw, "a P law", "toy_p_no_c"),
        ControllerEntry("toy_p_claims_kanayama", ProportionalLaw, "a P law", "toy_p_claims_kanayama",
                        c_law="kanayama", fixed_point=True),
        ControllerEntry("toy_p_claims_pid", ProportionalLaw, "a P law", "toy_p_claims_pid", c_law="pid"),
        ControllerEntry("slow_kanayama", SlowKanayama, "slow Kanayama", "slow_kanayama", c_law="kanayama"),
    ]  # fmt: skip
    for entry in entries:
        register_controller(entry)
    yield
    for entry in entries:
        unregister_controller(entry.name)


@pytest.mark.parametrize(("name", "message"), [
    ("toy_p_no_c", "cannot export the toy_p_no_c controller: it brings no C"),
    ("toy_p_claims_kanayama", "cannot export the toy_p_claims_kanayama controller: its registry entry claims the C "
                              "law 'kanayama', but it is a ProportionalLaw, not a KanayamaController"),
    ("toy_p_claims_pid", "cannot export the toy_p_claims_pid controller: its registry entry claims the C law 'pid', "
                         "which the C export does not have"),
])  # fmt: skip
@pytest.mark.parametrize("generate", [generate_c, generate_fixed_c], ids=["float", "fixed"])
def test_a_law_without_its_c_is_refused_by_name_in_one_line(registered, name, message, generate):
    with pytest.raises(ValueError) as refusal:
        generate(load_policy(name))
    assert str(refusal.value).startswith(message) and "\n" not in str(refusal.value)


def test_a_law_with_float_c_only_exports_its_own_gains_and_is_refused_in_fixed_point(registered):
    header, source = generate_c(load_policy("slow_kanayama"))
    defines = [line for line in (header + source).splitlines() if line.startswith("#define KAN_")]
    assert {"#define KAN_KX 0.5f", "#define KAN_KY 8.0f", "#define KAN_KTHETA 4.0f"} <= set(defines)  # its own gains
    with pytest.raises(ValueError, match=r"^cannot export the slow_kanayama controller in fixed point: its registry "
                                         r"entry brings no fixed-point C \(fixed_point=False\)"):
        generate_fixed_c(load_policy("slow_kanayama"))
