"""Reference tests: the RPV of Example 3.1 (Section 3.4.1, listing B.1, Table 3.1)."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.errors import DimensionError, InputError
from dvsc.models import RPV_TABLE_3_1_EIGENVALUES, RPVParameters, rpv_plant


def test_rpv_shapes_and_listing_b1_C():
    sys = rpv_plant()
    assert (sys.nstates, sys.ninputs, sys.noutputs) == (6, 2, 2)
    np.testing.assert_array_equal(np.asarray(sys.C), [[0, 1, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0]])
    np.testing.assert_array_equal(np.asarray(sys.A)[3], [0, 0, 1, 0, 0, 0])  # ERRATA row 4
    np.testing.assert_array_equal(np.asarray(sys.B)[4:], 30 * np.eye(2))


def test_rpv_eigenvalues_table_3_1(printed):
    """Table 3.1: -30, -30, -5.67, -0.26, 0.69 +/- 0.25j (to the printed digits;
    -5.6757 is printed truncated as -5.67, the others rounded)."""
    ev = np.linalg.eigvals(np.asarray(rpv_plant().A))
    ev = np.array(sorted(ev, key=lambda z: (z.real, z.imag)))
    printed(ev.real, [["-30", "-30", "-5.67", "-0.26", "0.69", "0.69"]], "Re eig(A_p) (Table 3.1)")
    printed(ev.imag, [["0", "0", "0", "0", "-0.25", "0.25"]], "Im eig(A_p) (Table 3.1)")
    assert len(RPV_TABLE_3_1_EIGENVALUES) == 6
    # unstable plant (Section 3.4.1)
    assert max(ev.real) > 0


def test_rpv_parameters_validate():
    with pytest.raises(DimensionError, match="B has 5 rows"):
        RPVParameters(B=np.zeros((5, 2)))
    with pytest.raises(DimensionError, match="square"):
        RPVParameters(A=np.zeros((6, 5)))
    with pytest.raises(InputError, match="finite"):
        RPVParameters(A=np.full((6, 6), np.nan))
    p = RPVParameters().replace(C=np.eye(6))
    assert rpv_plant(p).noutputs == 6
