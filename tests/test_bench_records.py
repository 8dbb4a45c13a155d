"""Benchmark records (bench/results/) against their schema, and the tables generated from them."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest
from pydantic import ValidationError

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

import record  # noqa: E402  (bench/record.py)
import tables  # noqa: E402  (bench/tables.py)

RECORDS = sorted((ROOT / "bench" / "results").glob("*.json"))
HELPERS = {"machine", "record", "tables"}


def test_there_are_records():
    assert len(RECORDS) >= 10


@pytest.mark.parametrize("path", RECORDS, ids=[p.name for p in RECORDS])
def test_committed_record_is_valid(path: Path):
    rec = record.Record.model_validate(json.loads(path.read_text(encoding="utf-8")))
    assert path.name == record.record_path(rec.name, rec.machine.model_dump()).name  # one file per name and machine
    assert f"{rec.benchmark}.py" in rec.command or rec.command.startswith("panosuncg ")
    if rec.benchmark != "build":
        assert (ROOT / "bench" / f"{rec.benchmark}.py").is_file()
    if not rec.machine.flags or not rec.machine.libraries:  # older or imported records say why
        assert "no ISA flag" in rec.notes or "imported from RESULTS.md" in rec.notes


def test_every_bench_script_writes_a_record():
    scripts = [p for p in (ROOT / "bench").glob("*.py") if p.stem not in HELPERS]
    assert len(scripts) >= 15
    missing = [p.name for p in scripts if "write_record(" not in p.read_text(encoding="utf-8")]
    assert not missing, f"bench scripts without write_record: {missing}"


def test_write_record_validates_and_names_the_file(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(ROOT / "bench" / "bench_x.py"), "--out", str(ROOT / "bench" / "y.json")])
    out = record.write_record("x_test", what="a figure for the test", parameters={"p": Path("/tmp/z")},
                              figures={"t_s": (1.5, "s")}, data={"a": (1, 2)}, path=tmp_path / "r.json")
    rec = record.Record.model_validate(json.loads(out.read_text()))
    assert rec.benchmark == "bench_x" and rec.figures["t_s"].value == 1.5 and rec.data == {"a": [1, 2]}
    assert rec.command == "python bench/bench_x.py --out bench/y.json"
    assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", rec.commit)
    assert rec.machine.cores >= 1 and "python" in rec.machine.libraries
    assert record.record_path("x_test", rec.machine.model_dump(), tmp_path).name.startswith("x_test.")
    with pytest.raises(ValidationError):
        record.write_record("x_test", what="no figures at all", parameters={}, figures={}, path=tmp_path / "bad.json")
    assert not (tmp_path / "bad.json").exists() and (tmp_path / "bad.json.invalid").is_file()
    assert record.slug("Scan v2 (1M).ply") == "scan_v2_1m_ply"


def test_a_malformed_record_is_an_error_naming_its_file(tmp_path):
    (tmp_path / "r.json").write_text('{"schema": 1, "name": "r"}')
    with pytest.raises(SystemExit, match=r"r\.json: not a valid benchmark record"):
        record.load_records(tmp_path)


def test_committed_tables_equal_the_generated_ones():
    recs = record.load_records()
    for path in tables.FILES:
        text = path.read_text(encoding="utf-8")
        assert "<!-- bench:table:" in text, path
        assert tables.update(text, recs, path.parent) == text, f"{path.name}: run bench/tables.py"


def test_a_changed_record_changes_the_table():
    recs = record.load_records()
    key = next(iter(k for k, _, _, _ in tables.TABLES["readme-perf"]["rows"]))
    before = tables.render_table("readme-perf", recs)
    fig = tables.TABLES["readme-perf"]["rows"][0][1]
    recs[f"{key}.json"].figures[fig].value += 1.0
    assert tables.render_table("readme-perf", recs) != before
    assert tables.fmt(0.856, "s") == "0.856 s" and tables.fmt(30604.1, "triangles") == "30,604"
    assert tables.fmt(6.54, "x") == "6.5x" and tables.fmt(0.1, "s") == "0.100 s" and tables.fmt(0, "frames") == "0"
    assert tables.fmt(14.0, "s") == "14.0 s"


def test_a_short_table_names_its_records_and_links_the_folder():
    recs = record.load_records()
    text = tables.render_table("readme-perf", recs)
    assert "Records in [bench/results/](bench/results/): `render_apartment_512`" in text
    assert ".json)" not in text
    assert ".json)" in tables.render_table("render-frame", recs)
