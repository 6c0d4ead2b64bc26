"""Tests of otbench.bench.transport.dotmark_files: DOTmark's file layout, parsing, pairs and bad input.

The fixtures are tiny CSV folders written here (images of the regenerated classes, cut to a corner, and
hand-made ones); the real DOTmark files are never read by the tests.
"""

import numpy as np
import pytest

from otbench.bench.transport.dotmark_files import (
    FILE_CLASSES,
    FILE_FAMILY,
    N_PAIRS,
    check_folder,
    file_instances,
    image_measure,
    image_path,
    parse_image,
    standard_pairs,
)
from otbench.bench.transport.families import DOTMARK_CLASSES, dotmark_image
from otbench.errors import InputError


def _csv(img) -> str:
    return "\n".join(",".join(str(int(v)) for v in row) for row in img) + "\n"


def _image(cls: str, index: int, r: int = 32) -> np.ndarray:
    """A regenerated class's image as integers, kept on its 3 x 3 corner (tiny problems), or a dot pattern."""
    img = np.zeros((r, r), dtype=np.int64)
    if cls in DOTMARK_CLASSES:
        img[:3, :3] = np.round(1000 * dotmark_image(cls, r, index=index)[:3, :3]).astype(np.int64) + 1
    else:
        img[index % r, (2 * index) % r] = 7
    return img


def write_folder(root, resolutions=(32,), ids=range(1001, 1004), classes=FILE_CLASSES):
    for c in classes:
        for r in resolutions:
            for i in ids:
                p = image_path(root, c, r, i)
                p.parent.mkdir(parents=True, exist_ok=True)
                p.write_text(_csv(_image(c, i - 1001, r)))
    return root


def test_parse_image_reads_a_square_integer_matrix():
    """A CSV of r lines of r integers (blank lines ignored) becomes that int64 matrix."""
    img = parse_image("1,0,2\n3,4,5\n\n0,0,9\n", "f.csv", resolution=3)
    assert img.dtype == np.int64 and img.tolist() == [[1, 0, 2], [3, 4, 5], [0, 0, 9]]


@pytest.mark.parametrize("text, why", [
    ("1,2\n3,x\n", "'x' is not an integer"),
    ("1,2\n3,1.5\n", "'1.5' is not an integer"),
    ("1,2\n3,-4\n", "negative value -4"),
    ("1,2\n3\n", "ragged rows"),
    ("1,2,3\n4,5,6\n", "not square"),
    ("0,0\n0,0\n", "every value is 0"),
    ("\n\n", "empty"),
])
def test_parse_image_names_the_file_and_the_fault(text, why):
    """Each malformed file raises one InputError naming the file and what is wrong."""
    with pytest.raises(InputError, match="data32_1001.csv") as exc:
        parse_image(text, "C/data32_1001.csv")
    assert why in str(exc.value) and "\n" not in str(exc.value)


def test_parse_image_checks_the_side_its_name_gives():
    """A 2 x 2 file named as a 32 x 32 one is refused."""
    with pytest.raises(InputError, match="its name says 32 x 32"):
        parse_image("1,2\n3,4\n", "data32_1001.csv", resolution=32)


def test_image_measure_drops_zero_pixels_and_normalises():
    """Non-zero pixels become points (col, row) with masses summing to 1; zero pixels are left out."""
    x, a = image_measure(np.array([[0, 3], [1, 0]]))
    assert x.tolist() == [[1.0, 0.0], [0.0, 1.0]] and a.tolist() == [0.75, 0.25]


def test_standard_pairs_are_the_45_pairs_in_order():
    """All 45 pairs i < j of ids 1001..1010, lexicographic; k takes the first k; k outside 1..45 is refused."""
    pairs = standard_pairs()
    assert len(pairs) == len(set(pairs)) == N_PAIRS == 45
    assert all(1001 <= i < j <= 1010 for i, j in pairs) and pairs == sorted(pairs)
    assert standard_pairs(2) == [(1001, 1002), (1001, 1003)]
    for k in (0, 46):
        with pytest.raises(InputError, match="pairs"):
            standard_pairs(k)


def test_file_instances_read_every_class_of_the_layout(tmp_path):
    """Two pairs of every class at 32²: ids name class, resolution and images; the problems are the files' images."""
    root = write_folder(tmp_path / "Data")
    insts = file_instances(root, 32, pairs=2)
    assert [i.id for i in insts[:2]] == [f"{FILE_FAMILY}/WhiteNoise/r32/1001-1002",
                                         f"{FILE_FAMILY}/WhiteNoise/r32/1001-1003"]
    assert len(insts) == 20 and {i.params["cls"] for i in insts} == set(FILE_CLASSES)
    inst = insts[3]  # GRFrough, 1001-1003
    x, a = image_measure(_image("GRFrough", 0))
    y, b = image_measure(_image("GRFrough", 2))
    p = inst.problem
    assert inst.family == FILE_FAMILY and np.array_equal(p.x, x) and np.array_equal(p.a, a)
    assert np.allclose(p.b, b, rtol=1e-15, atol=0)


def test_file_instance_value_is_the_distance_between_two_dots(tmp_path):
    """One pixel at (0, 0) against one at (col 2, row 1): W1 = sqrt(5) exactly as the solver certifies it."""
    from otbench.transport.solve import solve

    root = write_folder(tmp_path / "Data", classes=("ClassicImages",))  # dots at (0, 0), (2, 1), (4, 2)
    r = solve(file_instances(root, 32, classes=("ClassicImages",))[0].problem)
    assert r.status == "optimal" and r.value == pytest.approx(np.sqrt(5.0), rel=1e-12)


def test_check_folder_names_what_is_missing(tmp_path):
    """A missing folder, class folder or file is one InputError naming it."""
    with pytest.raises(InputError, match="does not exist"):
        check_folder(tmp_path / "nope")
    root = write_folder(tmp_path / "Data", classes=("WhiteNoise",))
    with pytest.raises(InputError, match="no class folder 'GRFrough'"):
        check_folder(root, ("WhiteNoise", "GRFrough"), (32,), (1001,))
    with pytest.raises(InputError, match=r"data64_1001\.csv is missing"):
        check_folder(root, ("WhiteNoise",), (32, 64), (1001,))
    (root / "WhiteNoise" / "data32_1002.csv").unlink()
    with pytest.raises(InputError, match=r"data32_1002\.csv is missing"):
        file_instances(root, 32, classes=("WhiteNoise",))
