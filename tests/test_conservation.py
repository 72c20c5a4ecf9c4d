"""Conservation with a kernel per particle (issue 18, item 2): measured, and able to tell."""

from __future__ import annotations

import numpy as np
import pytest

from sphsym.api import conservation


@pytest.fixture(scope="module")
def rows():
    return {(r["form"], r["dh/dx terms"]): r for r in conservation.measure(lattice="sc", radius=3.0)}


def test_symmetric_forms_conserve_linear_momentum_to_rounding(rows):
    for form in ("eq33 (r/(h_i+h_j))", "tensor mean", "kernel mean"):
        assert rows[(form, "without")]["linear"] <= 1e-12 and rows[(form, "without")]["pair_defect"] == 0


def test_position_dependent_h_and_one_sided_forms_do_not(rows):
    for form in ("eq33 (r/(h_i+h_j))", "tensor mean", "kernel mean"):
        assert rows[(form, "with")]["linear"] > 1e-6  # the dh/dx terms are not antisymmetric
    for form in ("gather (W_i)", "scatter (W_j)"):
        assert rows[(form, "without")]["linear"] > 1e-6 and rows[(form, "without")]["pair_defect"] > 0.1


def test_anisotropic_pair_forces_are_not_central(rows):
    """Even the conserving forms lose angular momentum: the force is not along x_i - x_j."""
    assert all(r["angular"] > 1e-6 for r in rows.values())


def test_the_measurement_sees_conservation_when_it_holds():
    """Spherical kernels everywhere (anisotropy 0: G = I): central forces, so angular momentum is conserved too."""
    assert np.array_equal(conservation.tensor_field(np.ones((2, 3)), 0, 0.0), np.broadcast_to(np.eye(3), (2, 3, 3)))
    got = {(r["form"], r["dh/dx terms"]): r for r in conservation.measure(lattice="sc", radius=3.0, amplitude=0.0)}
    assert got[("kernel mean", "without")]["angular"] <= 1e-12
    assert got[("kernel mean", "without")]["linear"] <= 1e-12
