"""`servonet-data check`: a refusal naming file and row for each corruption of a real sim dataset."""

from __future__ import annotations

import csv
import json
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import file_digests
from servonet.data.check import check_dataset, load_dataset
from servonet.data.format import FRAMES_DIR, HEADER, LABELS_FILE, frame_name
from servonet.data.image import encode_png
from servonet.errors import DatasetError

K = 7  # the corrupted frame / row (labels.csv line K + 2)


def clone(src: Path, dst: Path) -> Path:
    """Copy of a dataset: PNGs hard-linked (corruptions replace them, never edit in place)."""
    (dst / FRAMES_DIR).mkdir(parents=True)
    for f in (src / FRAMES_DIR).iterdir():
        os.link(f, dst / FRAMES_DIR / f.name)
    for f in src.iterdir():
        if f.is_file():
            shutil.copy2(f, dst / f.name)
    return dst


def read_rows(d: Path) -> list[list[str]]:
    with open(d / LABELS_FILE, newline="") as fh:
        return list(csv.reader(fh))


def write_rows(d: Path, rows: list[list[str]]) -> None:
    with open(d / LABELS_FILE, "w", newline="") as fh:
        csv.writer(fh, lineterminator="\n").writerows(rows)


def set_cell(d: Path, row: int, col: str, value: str) -> None:
    rows = read_rows(d)
    rows[row + 1][HEADER.index(col)] = value
    write_rows(d, rows)


def replace_png(d: Path, index: int, data: bytes) -> None:
    path = d / FRAMES_DIR / frame_name(index)
    path.unlink()  # break the hard link first
    path.write_bytes(data)


def png(d: Path, index: int) -> Path:
    return d / FRAMES_DIR / frame_name(index)


def _truncated(d):
    replace_png(d, K, png(d, K).read_bytes()[:-100])
    return png(d, K), K + 2, "truncated PNG"


def _missing_image(d):
    png(d, K).unlink()
    return png(d, K), K + 2, "missing image"


def _extra_column(d):
    rows = read_rows(d)
    write_rows(d, [r + (["extra"] if i == 0 else ["1"]) for i, r in enumerate(rows)])
    return d / LABELS_FILE, 1, "unexpected column(s) ['extra']"


def _missing_column(d):
    rows = read_rows(d)
    j = HEADER.index("tcp_z")
    write_rows(d, [r[:j] + r[j + 1 :] for r in rows])
    return d / LABELS_FILE, 1, "missing column(s) ['tcp_z']"


def _nan_label(d):
    set_cell(d, K, "v_task_2", "nan")
    return d / LABELS_FILE, K + 2, "v_task_2='nan' is not finite"


def _inf_label(d):
    set_cell(d, K, "v_task_3", "-inf")
    return d / LABELS_FILE, K + 2, "v_task_3='-inf' is not finite"


def _non_unit_label(d):
    rows = read_rows(d)
    for c in ("v_task_1", "v_task_2", "v_task_3"):
        j = HEADER.index(c)
        rows[K + 1][j] = repr(0.8 * float(rows[K + 1][j]))
    write_rows(d, rows)
    return d / LABELS_FILE, K + 2, "linear label part has norm 0.800000"


def _wrong_size(d):
    replace_png(d, K, encode_png(np.zeros((240, 320, 3), np.uint8), 1))
    return png(d, K), K + 2, "image is 240x320 (HxW), meta.json says 480x640"


def _empty_csv(d):
    (d / LABELS_FILE).write_text("")
    return d / LABELS_FILE, None, "empty file"


def _header_only(d):
    write_rows(d, read_rows(d)[:1])
    return d / LABELS_FILE, None, "no data rows"


def _duplicate_name(d):
    set_cell(d, K + 1, "image_filename", frame_name(K))
    return d / LABELS_FILE, K + 3, f"duplicate image_filename {frame_name(K)} (first on line {K + 2})"


def _orphan_png(d):
    shutil.copy(png(d, 0), png(d, 999999))
    return png(d, 999999), None, "orphan file"


def _non_numeric_cell(d):
    set_cell(d, K, "cell_col", "b")
    return d / LABELS_FILE, K + 2, "cell_col='b' is not an integer"


def _float_cell(d):
    set_cell(d, K, "cell_row", "1.5")
    return d / LABELS_FILE, K + 2, "cell_row='1.5' is not an integer"


def _short_row(d):
    rows = read_rows(d)
    rows[K + 1] = rows[K + 1][:-3]
    write_rows(d, rows)
    return d / LABELS_FILE, K + 2, "fields, header has"


def _stale_temp_file(d):
    (d / FRAMES_DIR / f".{frame_name(3)}.tmp").write_bytes(b"partial")
    return d / FRAMES_DIR / f".{frame_name(3)}.tmp", None, "orphan file"


def _edited_csv(d):
    set_cell(d, K, "tcp_x", "231.0")
    return d / LABELS_FILE, None, "changed after collection"


def _missing_meta(d):
    (d / "meta.json").unlink()
    return d / "meta.json", None, "missing"


CORRUPTIONS = [
    _truncated,
    _missing_image,
    _extra_column,
    _missing_column,
    _nan_label,
    _inf_label,
    _non_unit_label,
    _wrong_size,
    _empty_csv,
    _header_only,
    _duplicate_name,
    _orphan_png,
    _non_numeric_cell,
    _float_cell,
    _short_row,
    _stale_temp_file,
    _edited_csv,
    _missing_meta,
]


def test_tiny_dataset_is_clean(tiny_coarse_dataset):
    before = file_digests(tiny_coarse_dataset)
    assert check_dataset(tiny_coarse_dataset, decode=True) == []
    assert file_digests(tiny_coarse_dataset) == before


@pytest.mark.parametrize("corrupt", CORRUPTIONS, ids=lambda f: f.__name__.strip("_"))
def test_each_corruption_is_refused_naming_file_and_row(corrupt, tiny_coarse_dataset, tmp_path):
    d = clone(tiny_coarse_dataset, tmp_path / "ds")
    file, line, text = corrupt(d)
    before = file_digests(d)
    problems = check_dataset(d, decode=False)
    assert file_digests(d) == before, "check modified the dataset"
    hits = [p for p in problems if p.file == file and p.line == line and text in p.message]
    assert hits, f"no problem for {file} line {line} containing {text!r}; got:\n" + "\n".join(map(str, problems))
    shown = str(hits[0])
    assert str(file) in shown and (line is None or f"labels.csv line {line}" in shown)
    with pytest.raises(DatasetError, match="problem"):
        load_dataset(d)


def test_changed_png_bytes_are_found_by_decoding_check(tiny_coarse_dataset, tmp_path):
    d = clone(tiny_coarse_dataset, tmp_path / "ds")
    data = bytearray(png(d, K).read_bytes())
    data[len(data) // 2] ^= 0xFF  # same size, same header and IEND: only the CRC / decode tell
    replace_png(d, K, bytes(data))
    assert check_dataset(d, decode=False) == []
    problems = check_dataset(d, decode=True)
    assert any(p.file == png(d, K) and p.line == K + 2 and "CRC-32" in p.message for p in problems)


def _run_cli(argv, monkeypatch, capsys, tmp_path) -> tuple[int, str]:
    from servonet.cli import data as cli

    monkeypatch.setattr(sys, "argv", ["servonet-data", *argv, f"hydra.run.dir={tmp_path / 'hydra'}"])
    code = 0
    try:
        cli.main()
    except SystemExit as exc:
        code = int(exc.code or 0)
    return code, capsys.readouterr().out


def test_cli_check_exit_codes_and_lines(tiny_coarse_dataset, tmp_path, monkeypatch, capsys):
    code, out = _run_cli(["check", str(tiny_coarse_dataset)], monkeypatch, capsys, tmp_path)
    assert code == 0 and "OK" in out
    d = clone(tiny_coarse_dataset, tmp_path / "ds")
    _nan_label(d)
    _missing_image(d)
    code, out = _run_cli(["check", str(d)], monkeypatch, capsys, tmp_path)
    lines = out.strip().splitlines()
    assert code == 1
    assert any(f"{d / LABELS_FILE} (labels.csv line {K + 2}): v_task_2='nan'" in ln for ln in lines)
    assert any(f"{png(d, K)} (labels.csv line {K + 2}): missing image" in ln for ln in lines)
    meta = json.loads((d / "meta.json").read_text())
    assert meta["complete"] is True


def test_cli_translates_positional_dir_for_hydra(tmp_path):
    from servonet.cli.data import translate_argv

    odd = tmp_path / "a b,c=d'e"
    odd.mkdir()
    assert translate_argv(["p", "check", "/data/x", "decode=false"]) == [
        "p",
        "cmd=check",
        "dir=/data/x",
        "decode=false",
    ]
    assert translate_argv(["p", "stats", str(odd)]) == ["p", "cmd=stats", "dir='" + str(odd).replace("'", "\\'") + "'"]
    assert translate_argv(["p", "cmd=check", "dir=/x"]) == ["p", "cmd=check", "dir=/x"]
