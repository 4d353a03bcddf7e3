import numpy as np
import pytest
from scipy import ndimage

from garment_perception.bench.segmentation import iou
from garment_perception.errors import BadImageError, EmptyMaskError, InvalidDepthError
from garment_perception.imaging.depth import (
    back_project,
    depth_band_mask,
    depth_noise,
    depth_to_metres,
    object_depth_range,
    read_intrinsics,
)
from garment_perception.imaging.segmentation import clean_mask, grabcut_mask

from tests.shapes import SHIRT, TROUSERS, mask_of


def photo_of(mask, *, seed=0, garment=(40, 60, 200)):
    """A garment of one colour on a textured, noisy floor (wood-like stripes)."""
    rng = np.random.default_rng(seed)
    h, w = mask.shape
    stripes = (np.sin(np.arange(w) / 3.0) * 25 + 120).astype(np.int16)
    floor = np.stack([stripes + 30, stripes, stripes - 30], axis=-1)[None].repeat(h, 0)
    img = floor + rng.integers(-20, 20, (h, w, 3))
    img[mask] = np.asarray(garment) + rng.integers(-15, 15, (int(mask.sum()), 3))
    return np.clip(img, 0, 255).astype(np.uint8)


@pytest.mark.parametrize("outline", [SHIRT, TROUSERS], ids=["shirt", "trousers"])
def test_grabcut_finds_a_garment_on_a_textured_floor(outline):
    truth = mask_of(outline, size=240)
    found = grabcut_mask(photo_of(truth))
    assert iou(found, truth) > 0.95


def test_grabcut_is_deterministic():
    photo = photo_of(mask_of(SHIRT, size=200), seed=3)
    assert np.array_equal(grabcut_mask(photo), grabcut_mask(photo))


@pytest.mark.parametrize("bad, message", [
    (np.zeros((50, 50), np.uint8), "RGB"),
    (np.zeros((50, 50, 3), np.float32), "uint8"),
    (np.zeros((8, 8, 3), np.uint8), "at least 16"),
])
def test_grabcut_rejects_what_is_not_a_photo(bad, message):
    with pytest.raises(BadImageError, match=message):
        grabcut_mask(bad)


def test_a_uniform_photo_has_no_garment():
    with pytest.raises(EmptyMaskError):
        grabcut_mask(np.full((60, 80, 3), 128, np.uint8))


def test_clean_mask_keeps_the_largest_piece_and_fills_it():
    m = np.zeros((40, 40), bool)
    m[5:30, 5:30] = True
    m[10:15, 10:15] = False
    m[35:38, 35:38] = True
    c = clean_mask(m, radius=0)
    assert c.sum() == 25 * 25 and not c[36, 36]
    with pytest.raises(EmptyMaskError):
        clean_mask(np.zeros((9, 9), bool))


def test_ctu_polygon_masks_are_matched_by_grabcut_on_the_flat_pants(shared_data):
    # measured, not tuned: the flat pants give IoU 0.63 (a spot-lit floor patch is taken
    # for garment); this guards against the segmentation getting worse
    from garment_perception.bench.segmentation import polygon_mask_iou

    r = polygon_mask_iou(shared_data / "garments" / "ctu-examples")
    ious = {row["file"]: row["iou"] for row in r["images"]}
    assert len(ious) == 3 and ious["cloC00023.png"] > 0.55


def test_depth_in_millimetres_and_metres_agree():
    mm = np.array([[0, 1000], [2500, 65535]], np.uint16)
    m = depth_to_metres(mm)
    assert np.isnan(m[0, 0]) and m[0, 1] == 1.0 and m.dtype == np.float32
    f = depth_to_metres(np.array([[np.nan, 1.0], [-1.0, np.inf]]))
    assert np.isfinite(f).sum() == 1


@pytest.mark.parametrize("bad, message", [
    (np.zeros((4, 4), np.uint16), "no valid pixel"),
    (np.full((4, 4), np.nan), "no valid pixel"),
    (np.zeros((4, 4), np.int32), "dtype"),
    (np.zeros((2, 4, 4), np.uint16), "2-D"),
])
def test_bad_depth_is_refused(bad, message):
    with pytest.raises(InvalidDepthError, match=message):
        depth_to_metres(bad)


def test_the_depth_band_keeps_the_nearest_object():
    d = np.full((60, 60), 3000, np.uint16)
    d[10:50, 20:40] = 1200
    d[0:5, 0:5] = 0
    m = depth_band_mask(d, radius=0)
    assert m[30, 30] and not m[2, 50] and m.sum() == 40 * 20
    with pytest.raises(InvalidDepthError, match="no valid depth between"):
        depth_band_mask(d, near=0.1, far=0.2)


def test_scattered_dropouts_inside_the_band_are_the_object_s_not_a_notch_at_its_side():
    rng = np.random.default_rng(0)
    d = np.zeros((120, 160), np.float32)
    d[20:100, 40:120] = 1.0
    d[rng.random(d.shape) < 0.3] = np.nan  # 30 % of the pixels lost at random
    d[55:65, 110:120] = np.nan  # a notch of no return cut into the right side
    square = np.zeros(d.shape, bool)
    square[20:100, 40:120] = True
    square[55:65, 110:120] = False
    assert iou(depth_band_mask(d), square) < 0.5  # the opening wears the square away
    m = depth_band_mask(d, holes=64)
    assert iou(m, square) > 0.95 and not m[60, 115]  # its edge frays a pixel or two


def _towel_before_a_wall(gap_m):
    """A towel held at its top, a flap 5 cm in front of its lower part, a wall behind."""
    d = np.zeros((120, 120), np.float32)
    d[:, :100] = 1.0 + 0.05 + gap_m       # the wall, behind the towel's back (1.05 m)
    d[10:110, 30:70] = np.linspace(1.0, 1.05, 100)[:, None]  # sloping back
    d[70:110, 50:70] = 0.97               # the flap, a jump in front
    return d


@pytest.mark.parametrize("gap_m", [0.1, 0.3])
def test_the_object_s_depths_leave_out_a_wall_close_behind(gap_m):
    d = _towel_before_a_wall(gap_m)
    assert depth_band_mask(d, radius=0).sum() > 100 * 100  # the band holds the wall
    near, far = object_depth_range(d, (50, 10))
    m = depth_band_mask(d, near=near, far=far, radius=0)
    assert m.sum() == 100 * 40  # the towel and its flap, though the flap is a jump away
    assert not m[:, :30].any() and not m[:10].any()


def test_an_object_thinner_than_the_median_still_has_its_depths():
    d = np.zeros((40, 40), np.uint16)
    d[20:23, 20:23] = 1000  # 3 x 3 pixels: a 5 x 5 median sees only background
    near, far = object_depth_range(d, (21, 20))
    assert near < 1.0 < far < 1.2


def test_the_object_s_depths_need_valid_pixels():
    with pytest.raises(InvalidDepthError, match="no valid pixel"):
        object_depth_range(np.zeros((20, 20), np.uint16), (5, 5))


def test_back_projection_inverts_the_pinhole():
    K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
    z = np.full((480, 640), 2.0, np.float32)
    p = back_project([[420, 140]], z, K)[0]
    assert np.allclose(p, [0.4, -0.4, 2.0])


def test_intrinsics_files(tmp_path):
    (tmp_path / "a.json").write_text('{"fx": 570, "fy": 570, "cx": 319.5, "cy": 239.5}')
    assert read_intrinsics(tmp_path / "a.json")[0, 2] == 319.5
    (tmp_path / "b.json").write_text('{"f": 1}')
    with pytest.raises(InvalidDepthError, match="need 'K'"):
        read_intrinsics(tmp_path / "b.json")


@pytest.mark.parametrize("radius", [0, 2])
@pytest.mark.parametrize("where", [(6, 7), (37, 51), (125, 8), (125, 145)])
def test_clean_mask_is_the_same_wherever_the_object_lies_in_the_frame(radius, where):
    # it works on the foreground's bounding box: the answer must not depend on it
    rng = np.random.default_rng(3)
    blob = ndimage.gaussian_filter(rng.random((50, 70)), 3) > 0.5
    alone = clean_mask(np.pad(blob, 10), radius=radius)[10:-10, 10:-10]
    frame = np.zeros((180, 222), bool)
    y, x = where
    frame[y:y + 50, x:x + 70] = blob
    got = clean_mask(frame, radius=radius)
    assert got.sum() == alone.sum() and np.array_equal(got[y:y + 50, x:x + 70], alone)


def test_holes_are_filled_as_scipy_fills_them():
    from garment_perception.imaging.masks import fill_holes

    rng = np.random.default_rng(11)
    for _ in range(300):  # speckle of every density: holes in holes, holes on the border
        h, w = rng.integers(1, 40, 2)
        m = rng.random((h, w)) < rng.uniform(0.2, 0.95)
        assert np.array_equal(fill_holes(m), ndimage.binary_fill_holes(m))
    with pytest.raises(BadImageError, match="2-D"):
        fill_holes(np.zeros((2, 2, 2), bool))


def test_depth_noise_measures_the_sensor_not_the_surface_s_slant_or_steps():
    rng = np.random.default_rng(1)
    y, x = np.mgrid[0:200, 0:300]
    surface = (1.5 + 0.004 * x + 0.002 * y).astype(np.float32)  # a slanted plane
    surface[:, 150:] += 0.03  # and a 3 cm step: the surface's own, not noise
    assert depth_noise(surface) < 1e-4
    for sigma in (0.002, 0.005, 0.011):
        noisy = surface + rng.normal(0.0, sigma, surface.shape).astype(np.float32)
        assert depth_noise(noisy) == pytest.approx(sigma, rel=0.1)
    # disparity steps (here 6 mm) over noise of 3 mm, as a structured-light sensor shows
    quantised = np.round((surface + rng.normal(0.0, 0.003, surface.shape)) / 0.006) * 0.006
    assert 0.003 < depth_noise(quantised) < 0.005
    # only the mask's pixels are read, NaN is no measurement, too few give 0
    noisy = surface + rng.normal(0.0, 0.01, surface.shape).astype(np.float32)
    calm = np.zeros(surface.shape, bool)
    calm[:, :100] = True
    mixed = np.where(calm, surface, noisy)
    assert depth_noise(mixed, calm) < 1e-4 and depth_noise(mixed) > 0.005
    holes = noisy.copy()
    holes[rng.random(holes.shape) < 0.3] = np.nan
    assert depth_noise(holes) == pytest.approx(0.01, rel=0.1)
    assert depth_noise(noisy[:3, :3]) == 0.0
