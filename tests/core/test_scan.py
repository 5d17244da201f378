import numpy as np
import pytest

from lsn.errors import InputError
from lsn.scan import LaserScan


def test_no_return_stays_distinguishable():
    scan = LaserScan(
        ranges=np.array([1.0, np.inf, np.nan, 0.0, 9.0, 2.0]),
        angle_min=0.0, angle_increment=np.pi / 2, range_min=0.1, range_max=8.0,
    )
    assert scan.valid().tolist() == [True, False, False, False, False, True]
    pts = scan.points()
    np.testing.assert_allclose(pts, [[1.0, 0.0], [2.0 * np.cos(5 * np.pi / 2), 2.0 * np.sin(5 * np.pi / 2)]], atol=1e-12)
    full = scan.points(only_valid=False)
    assert full.shape == (6, 2) and np.isnan(full[1]).all() and np.isnan(full[4]).all()
    # The raw ranges are kept as they were.
    assert np.isinf(scan.ranges[1]) and scan.ranges[4] == 9.0


def test_bad_scans():
    with pytest.raises(InputError, match="1-D"):
        LaserScan(np.zeros((2, 3)), 0.0, 0.1)
    with pytest.raises(InputError, match="angle_increment"):
        LaserScan(np.ones(3), 0.0, 0.0)
    with pytest.raises(InputError, match="intensities"):
        LaserScan(np.ones(3), 0.0, 0.1, intensities=np.ones(2))
