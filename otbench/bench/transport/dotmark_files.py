"""The real DOTmark images, read from a folder the user gives: the ``dotmark-files`` family.

Schrieber, Schuhmacher & Gottschlich (2017), *DOTmark -- a benchmark for
discrete optimal transport* (IEEE Access 5), publish ten classes of ten images
at 32², 64², 128², 256² and 512² pixels, one CSV file per image: ``r`` lines of
``r`` comma-separated non-negative integers (grey values). This module reads
that layout::

    FOLDER/<Class>/data<RES>_<ID>.csv      e.g. FOLDER/GRFsmooth/data64_1003.csv

with ``<Class>`` one of :data:`FILE_CLASSES`, ``<RES>`` one of
:data:`FILE_RESOLUTIONS` and ``<ID>`` one of :data:`FILE_IDS` (1001 ... 1010).
The files are not shipped with otbench (the public copy states no licence);
``docs/transport-families.md`` says where to get them.

A problem is W between two images of one class and resolution, each a measure
on its pixel centres ``(col, row)`` in pixel units, mass = grey value / the
image's total (so both totals are 1). **Pixels of value 0 are left out** (they
carry no mass; W is unchanged), as the regenerated ``dotmark`` family does;
``params["pixels"]`` keeps ``r * r``. The standard pairs of a class and
resolution are the 45 pairs ``(i, j)``, ``i < j``, of its ten images, in
lexicographic order (:func:`standard_pairs`); the bench takes the first ``k``.

Parsing (:func:`parse_image`), the pair logic and the measure
(:func:`image_measure`) are pure; :func:`check_folder` and
:func:`read_images` are the only functions that touch the file system. Every
file a call needs is found and parsed before any problem is built: a missing
folder, class, resolution or file, or a malformed file (not numbers, a negative
or non-integer value, ragged rows, not square, all zeros) raises one
:class:`~otbench.errors.InputError` naming the file and what is wrong.

The loader lives in the benches layer, beside the generated families, rather
than in :mod:`otbench.io`: it reads one benchmark's own file layout for the
bench, not a user's point table.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Sequence
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..._checks import check_choice, check_int
from ...errors import InputError, InputTypeError

__all__ = ["FILE_FAMILY", "FILE_CLASSES", "FILE_RESOLUTIONS", "FILE_IDS", "N_PAIRS", "standard_pairs",
           "image_path", "parse_image", "image_measure", "check_folder", "read_images", "file_instance",
           "file_instances"]

#: The family's name in the bench (apart from the regenerated ``dotmark``).
FILE_FAMILY = "dotmark-files"

#: DOTmark's ten classes, in the paper's order (folder names of the data set).
FILE_CLASSES = ("WhiteNoise", "GRFrough", "GRFmoderate", "GRFsmooth", "LogGRF", "LogitGRF", "CauchyDensity",
                "Shapes", "ClassicImages", "MicroscopyImages")

#: The resolutions of the data set (``r`` in ``data<r>_<ID>.csv``: ``r x r`` pixels).
FILE_RESOLUTIONS = (32, 64, 128, 256, 512)

#: The image ids of each class and resolution.
FILE_IDS = tuple(range(1001, 1011))

#: The standard pairs of a class and resolution: every pair of its ten images.
N_PAIRS = len(FILE_IDS) * (len(FILE_IDS) - 1) // 2


def standard_pairs(k: int | None = None) -> list[tuple[int, int]]:
    """The first ``k`` (default all 45) standard pairs ``(i, j)`` of image ids, ``i < j``, lexicographic.

    Examples
    --------
    >>> standard_pairs(3)
    [(1001, 1002), (1001, 1003), (1001, 1004)]
    """
    k = N_PAIRS if k is None else check_int("pairs", k, low=1, high=N_PAIRS)
    return list(itertools.combinations(FILE_IDS, 2))[:k]


def image_path(folder: str | os.PathLike, cls: str, resolution: int, image_id: int) -> Path:
    """``folder/<cls>/data<resolution>_<image_id>.csv`` (the data set's own layout)."""
    return Path(folder) / cls / f"data{resolution}_{image_id}.csv"


def parse_image(text: str, name: str = "<text>", resolution: int | None = None) -> np.ndarray:
    """One DOTmark image from the text of its CSV file: a square ``int64`` matrix, non-negative, not all zero.

    Parameters
    ----------
    text : str
        Lines of comma-separated integers (blank lines and surrounding spaces ignored).
    name : str
        The file's name, for the messages.
    resolution : int, optional
        The side the file must have (from its name).

    Raises
    ------
    InputError
        One line naming ``name`` and what is wrong: no rows, a value that is
        not a non-negative integer, rows of different lengths, not square (or
        not ``resolution`` x ``resolution``), all zeros.
    """
    rows = [line.split(",") for line in text.splitlines() if line.strip()]
    if not rows:
        raise InputError(f"DOTmark file {name}: empty (expected rows of comma-separated non-negative integers)")
    width = len(rows[0])
    for i, row in enumerate(rows):
        if len(row) != width:
            raise InputError(f"DOTmark file {name}: ragged rows (row 1 has {width} values, row {i + 1} has {len(row)})")
    try:
        img = np.array([[int(v) for v in row] for row in rows], dtype=np.int64)
    except (ValueError, OverflowError):
        bad = next((v.strip() for row in rows for v in row if not v.strip().lstrip("+-").isdigit()), None)
        what = f"{bad!r} is not an integer" if bad is not None else "a value does not fit in 64 bits"
        raise InputError(f"DOTmark file {name}: {what} (expected non-negative integer grey values)") from None
    if img.shape[0] != img.shape[1]:
        raise InputError(f"DOTmark file {name}: not square ({img.shape[0]} rows of {img.shape[1]} values)")
    if resolution is not None and img.shape[0] != resolution:
        raise InputError(f"DOTmark file {name}: {img.shape[0]} x {img.shape[1]} pixels, but its name says "
                         f"{resolution} x {resolution}")
    if (img < 0).any():
        raise InputError(f"DOTmark file {name}: negative value {int(img.min())} (grey values must be >= 0)")
    if not img.any():
        raise InputError(f"DOTmark file {name}: every value is 0 (an image must carry mass)")
    return img


def image_measure(img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The measure of an image: the centres ``(col, row)`` of its non-zero pixels and their masses (total 1)."""
    img = np.asarray(img)
    r, c = img.shape
    cols, rows = np.meshgrid(np.arange(c, dtype=np.float64), np.arange(r, dtype=np.float64), indexing="xy")
    v = img.ravel().astype(np.float64)
    keep = v > 0
    return np.column_stack([cols.ravel()[keep], rows.ravel()[keep]]), v[keep] / v[keep].sum()


def _check_request(classes, resolutions) -> tuple[tuple[str, ...], tuple[int, ...]]:
    classes = (classes,) if isinstance(classes, str) else tuple(classes)
    resolutions = (resolutions,) if isinstance(resolutions, int) else tuple(resolutions)
    if not classes or not resolutions:
        raise InputError("classes and resolutions must each name at least one entry")
    for c in classes:
        check_choice("classes (each)", c, FILE_CLASSES)
    for r in resolutions:
        if check_int("resolutions (each)", r, low=2) not in FILE_RESOLUTIONS:
            raise InputError(f"resolutions (each) must be one of {', '.join(map(str, FILE_RESOLUTIONS))}, got {r}")
    return tuple(dict.fromkeys(classes)), tuple(dict.fromkeys(resolutions))


def check_folder(folder, classes: Sequence[str] = FILE_CLASSES, resolutions: Sequence[int] = FILE_RESOLUTIONS,
                 ids: Sequence[int] = FILE_IDS) -> Path:
    """The DOTmark folder, checked to hold every file of ``classes`` x ``resolutions`` x ``ids`` (not parsed).

    Raises
    ------
    InputError
        Naming the folder that does not exist, the class folder that is
        missing, or the first missing file (with how many are missing).
    """
    if not isinstance(folder, (str, os.PathLike)):
        raise InputTypeError(f"the DOTmark folder must be a path, got {type(folder).__name__}")
    classes, resolutions = _check_request(classes, resolutions)
    root = Path(folder)
    if not root.is_dir():
        raise InputError(f"DOTmark folder {str(root)!r} does not exist (expected <Class>/data<RES>_<ID>.csv in it)")
    for c in classes:
        if not (root / c).is_dir():
            raise InputError(f"DOTmark folder {str(root)!r} has no class folder {c!r}")
        missing = [image_path(root, c, r, i) for r in resolutions for i in ids
                   if not image_path(root, c, r, i).is_file()]
        if missing:
            raise InputError(f"DOTmark file {missing[0]} is missing ({len(missing)} files of class {c} at "
                             f"resolutions {', '.join(map(str, resolutions))} are missing)")
    return root


def read_images(folder, cls: str, resolution: int, ids: Sequence[int]) -> dict[int, np.ndarray]:
    """The images ``ids`` of one class and resolution, each parsed and checked (:func:`parse_image`)."""
    out = {}
    for i in ids:
        path = image_path(folder, cls, resolution, i)
        try:
            text = path.read_text(encoding="ascii")
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"DOTmark file {path}: cannot be read as text ({exc.__class__.__name__})") from None
        out[i] = parse_image(text, str(path), resolution)
    return out


def file_instance(cls: str, resolution: int, pair: tuple[int, int], img_i: np.ndarray, img_j: np.ndarray):
    """The problem W between two parsed images (pure): a :class:`~.families.FamilyInstance` of ``dotmark-files``.

    The id is ``"dotmark-files/<cls>/r<r>/<i>-<j>"``.
    """
    from ...transport.problem import TransportProblem
    from .families import FamilyInstance

    (x, a), (y, b) = image_measure(img_i), image_measure(img_j)
    i, j = pair
    params = dict(cls=cls, resolution=resolution, pair=(i, j), pixels=resolution * resolution)
    return FamilyInstance(f"{FILE_FAMILY}/{cls}/r{resolution}/{i}-{j}", FILE_FAMILY, TransportProblem(x, a, y, b),
                          MappingProxyType(params))


def file_instances(folder, resolution: int, *, classes: Sequence[str] = FILE_CLASSES, pairs: int = 1) -> list:
    """The first ``pairs`` standard pairs of each class of ``classes`` at ``resolution``, read from ``folder``.

    Every file needed is found and parsed before any problem is built.

    Parameters
    ----------
    folder : path
        DOTmark's data folder (``<Class>/data<RES>_<ID>.csv`` inside).
    resolution : int
        One of :data:`FILE_RESOLUTIONS`.
    classes : sequence of str
        Any of :data:`FILE_CLASSES` (default all ten).
    pairs : int
        How many standard pairs per class (1 ... 45, :func:`standard_pairs`).

    Returns
    -------
    list of FamilyInstance
        Class by class, pair by pair.

    Raises
    ------
    InputError
        As :func:`check_folder` and :func:`parse_image`, naming the file.
    """
    chosen = standard_pairs(pairs)
    ids = sorted({i for p in chosen for i in p})
    classes, (resolution,) = _check_request(classes, (resolution,))
    check_folder(folder, classes, (resolution,), ids)
    images = {c: read_images(folder, c, resolution, ids) for c in classes}
    return [file_instance(c, resolution, p, images[c][p[0]], images[c][p[1]]) for c in classes for p in chosen]
