"""Datasets as a folder of files with a ``manifest.csv`` (``file,label[,...]``)."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

from garment_perception.errors import DatasetError

__all__ = ["Dataset", "load_dataset"]


@dataclass(frozen=True)
class Dataset:
    """Files of a dataset and their labels.

    Attributes
    ----------
    root : Path
        The folder the file names are relative to.
    files : tuple of str
        File names, in manifest order.
    labels : tuple of str
        One label per file.
    """

    root: Path
    files: tuple[str, ...]
    labels: tuple[str, ...]

    @property
    def name(self) -> str:
        """str: the folder's name."""
        return self.root.name

    @property
    def paths(self) -> list[Path]:
        """List of Path: the files' full paths."""
        return [self.root / f for f in self.files]

    def __len__(self) -> int:
        return len(self.files)

    def first_classes(self, n: int) -> Dataset:
        """Keep the samples of the first ``n`` labels in sorted order."""
        if n < 1:
            raise DatasetError(f"the number of classes must be >= 1, got {n}")
        keep = set(sorted(set(self.labels))[:n])
        pairs = [(f, lab) for f, lab in zip(self.files, self.labels, strict=True) if lab in keep]
        return Dataset(self.root, tuple(p[0] for p in pairs), tuple(p[1] for p in pairs))


def load_dataset(folder, *, label_column: str | None = None, split: str | None = None,
                 skip_unlabelled: bool = False) -> Dataset:
    """Read ``folder/manifest.csv``.

    Parameters
    ----------
    folder : str or path-like
        A folder holding the files and a ``manifest.csv`` with a ``file`` column.
    label_column : str, optional
        The column holding the labels; by default ``label``, or ``class_id`` when the
        manifest has no ``label`` column (as Kimia-99's).
    split : str, optional
        Keep only the rows whose ``split`` column holds this value.
    skip_unlabelled : bool
        Skip rows with an empty label (a manifest may label only some of its files in a
        column) instead of failing on them.

    Returns
    -------
    Dataset
        File names and labels in manifest order.

    Raises
    ------
    DatasetError
        If the folder or manifest is missing, a column is absent, or a row is incomplete.

    Examples
    --------
    >>> load_dataset("no-such-folder")
    Traceback (most recent call last):
    ...
    garment_perception.errors.DatasetError: no-such-folder: no manifest.csv ...
    """
    root = Path(folder)
    manifest = root / "manifest.csv"
    if not manifest.is_file():
        raise DatasetError(f"{root}: no manifest.csv (a CSV with 'file' and label columns)")
    with manifest.open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        columns = reader.fieldnames or []
        if label_column is None:
            label_column = "label" if "label" in columns or "class_id" not in columns else (
                "class_id")
        for needed in ("file", label_column) + (("split",) if split is not None else ()):
            if needed not in columns:
                raise DatasetError(f"{manifest}: no {needed!r} column (columns: {columns})")
        rows = list(reader)
    files, labels = [], []
    for line, row in enumerate(rows, start=2):
        f, lab = (row.get("file") or "").strip(), (row.get(label_column) or "").strip()
        if split is not None and (row.get("split") or "").strip() != split:
            continue
        if f and not lab and skip_unlabelled:
            continue
        if not f or not lab:
            raise DatasetError(f"{manifest}:{line}: empty 'file' or {label_column!r}")
        files.append(f)
        labels.append(lab)
    if not files:
        which = f" in split {split!r}" if split is not None else ""
        raise DatasetError(f"{manifest}: no labelled rows{which}")
    return Dataset(root, tuple(files), tuple(labels))
