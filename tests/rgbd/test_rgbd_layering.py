"""Layering: M = ceil((zmax - zmin) / SH) layers; bounds go to the right layer."""

import numpy as np
import pytest

from lsn.rgbd.layering import LayeringConfig, assign_layers, n_layers


def test_layer_count_and_bounds():
    assert n_layers(0.0, 2.0, 0.25) == 8
    assert n_layers(0.0, 2.0, 0.2) == 10
    assert n_layers(0.0, 2.0, 0.3) == 7
    z = np.array([0.0, 0.2499, 0.25, 1.99, 2.0])
    np.testing.assert_array_equal(assign_layers(z, 0.0, 2.0, LayeringConfig(0.25)), [0, 0, 1, 7, 7])
    with pytest.raises(ValueError):
        LayeringConfig(0.0)
