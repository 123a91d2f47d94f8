"""The one twist normalization (labels and the controller's renormalize)."""

import numpy as np
import pytest

from servonet.errors import KinematicsError
from servonet.twist import normalize_twist


def test_parts_are_normalized_separately_and_gated_by_their_own_threshold():
    out = normalize_twist(np.array([3.0, 0.0, -4.0, 0.05, 0.0, 0.0]), 0.01, 0.1)
    np.testing.assert_allclose(out, [0.6, 0.0, -0.8, 0.0, 0.0, 0.0])  # |w| = 0.05 <= eta_2
    out = normalize_twist(np.array([0.0, 0.005, 0.0, 0.0, 0.3, -0.4]), 0.01, 0.1)
    np.testing.assert_allclose(out, [0.0, 0.0, 0.0, 0.0, 0.6, -0.8])  # |v| = 0.005 <= eta_1


def test_threshold_is_strict_and_batches_work():
    batch = np.array([[0.01, 0, 0, 0, 0, 0], [0.0, 0.02, 0, 0, 0, 2.0]])
    out = normalize_twist(batch, 0.01, 0.1)
    np.testing.assert_allclose(out, [[0, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 1]])
    assert np.all(np.isfinite(normalize_twist(np.zeros((4, 6)), 0.01, 0.1)))


def test_wrong_shape_is_a_clear_error():
    with pytest.raises(KinematicsError, match="6 components"):
        normalize_twist(np.zeros(5), 0.01, 0.1)
