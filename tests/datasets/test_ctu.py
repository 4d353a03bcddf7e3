import numpy as np
import pytest

from garment_perception.datasets.ctu import read_ctu_annotation
from garment_perception.errors import DatasetError


def test_folded_pants_annotation(shared_data):
    note = read_ctu_annotation(shared_data / "garments" / "ctu-examples" / "example"
                               / "cloA02321.yaml")
    assert (note.type, note.shape, note.rgb) == ("pants", "folded", "cloC02321.png")
    assert note.polygon.shape == (11, 2)
    folds = note.fold_lines
    assert set(folds) == {"fold_1", "fold_2"}
    for line, ends in folds.values():
        assert np.allclose(line.signed_distance(ends), 0.0, atol=1e-6)
    assert "crotch" in note.landmarks() and "fold_1" not in note.landmarks()


def test_bad_annotation_files(tmp_path):
    with pytest.raises(DatasetError, match="cannot read"):
        read_ctu_annotation(tmp_path / "missing.yaml")
    (tmp_path / "bad.yaml").write_text("poly_c: [[1, 2]\n")
    with pytest.raises(DatasetError, match="not a YAML"):
        read_ctu_annotation(tmp_path / "bad.yaml")
    (tmp_path / "short.yaml").write_text("poly_c: [[1, 2], [3, 4]]\nnode_names: [[a]]\n")
    with pytest.raises(DatasetError, match="2 polygon vertices but 1 names"):
        read_ctu_annotation(tmp_path / "short.yaml")
