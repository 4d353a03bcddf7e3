import numpy as np
import pytest

from garment_perception.sim.camera import XTION_K, Camera, look_at, structured_light_noise


def test_look_at_puts_the_target_on_the_principal_point():
    T = look_at([0.3, -1.2, 1.1], [0.1, 0.2, 0.9])
    cam = Camera(XTION_K, T)
    pix, z = cam.project(np.array([[0.1, 0.2, 0.9], [0.1, 0.2, 1.9]]))
    assert pix[0] == pytest.approx(XTION_K[:2, 2])
    assert z[0] == pytest.approx(np.linalg.norm([0.2, 1.4, 0.2]))
    assert pix[1, 1] < pix[0, 1]  # a point above the target is higher in the image
    with pytest.raises(ValueError, match="parallel"):
        look_at([0, 0, 0], [0, 0, 1])


def plane(z, h=120, w=160):
    return np.full((h, w), z)


def test_noise_grows_with_depth_and_is_quantised():
    rng = np.random.default_rng(0)
    near = structured_light_noise(plane(0.8), XTION_K, rng=rng, lateral_px=0)
    far = structured_light_noise(plane(2.5), XTION_K, rng=rng, lateral_px=0)
    assert 0.0008 < np.nanstd(near) < np.nanstd(far) < 0.03
    # depth comes from disparity steps of 1/8 px: few distinct values on a plane
    fb = XTION_K[0, 0] * 0.075
    d = fb / far[np.isfinite(far)]
    assert np.allclose(d * 8, np.round(d * 8), atol=1e-3)


def test_noise_is_seeded_and_drops_grazing_and_missing_pixels():
    h, w = 120, 160
    slope = plane(1.0) + (np.arange(w)[None, :] - 100) * 0.05  # 5 cm deeper per pixel
    depth = plane(1.0)
    depth[:, 100:] = slope[:, 100:]
    depth[:10] = np.nan
    a = structured_light_noise(depth, XTION_K, rng=np.random.default_rng(5))
    b = structured_light_noise(depth, XTION_K, rng=np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
    assert np.isnan(a[:6]).all()  # (lateral jitter may borrow a row or two from below)
    assert np.isnan(a[20:, 110:130]).mean() > 0.9  # seen at 85 degrees and more
    assert np.isfinite(a[20:, 20:80]).mean() > 0.95
    assert a.dtype == np.float32 and a.shape == (h, w)
