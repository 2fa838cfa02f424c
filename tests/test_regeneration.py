"""Committed results against a regeneration: changed cells are listed by table, row key and column."""

from __future__ import annotations

import shutil

from mrcascade.regeneration import compare_results, diff_tables, row_key_columns

from .conftest import ROOT


def _csv(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_rows_are_keyed_by_their_leading_text_columns():
    header = ["signal", "controller", "max_error_kN"]
    rows = [["fig11", "cascade", "0.1"], ["fig11", "olc_im", "0.2"], ["fig12", "cascade", "0.3"]]
    assert row_key_columns(header, rows) == [0, 1]
    # a numeric key column is used only when nothing else identifies the rows
    assert row_key_columns(["q", "nrmse"], [["3", "0.1"], ["4", "0.2"]]) == [0]
    assert row_key_columns(["a"], [["x"], ["x"]]) == []


def test_a_changed_cell_is_named_by_table_row_and_column(tmp_path):
    a = _csv(tmp_path / "a/t.csv", "signal,controller,mse\nfig11,cascade,1e-4\nfig11,olc_im,2e-3\n")
    b = _csv(tmp_path / "b/t.csv", "signal,controller,mse\nfig11,cascade,1.5e-4\nfig11,olc_im,2e-3\n")
    (change,) = diff_tables(a, b, "t.csv")
    assert (change.table, change.row, change.column, change.committed, change.produced) == (
        "t.csv", "signal=fig11, controller=cascade", "mse", "1e-4", "1.5e-4")  # fmt: skip


def test_added_and_removed_rows_and_columns_are_listed(tmp_path):
    a = _csv(tmp_path / "a/t.csv", "id,x\nr1,1\nr2,2\n")
    b = _csv(tmp_path / "b/t.csv", "id,x,y\nr1,1,5\nr3,3,6\n")
    changes = {(c.row, c.column): (c.committed, c.produced) for c in diff_tables(a, b)}
    assert changes[("(every row)", "y")] == ("", "column present")
    assert changes[("id=r2", "(row)")] == ("r2,2", "")
    assert changes[("id=r3", "(row)")] == ("", "r3,3,6")


def test_compare_results_on_the_committed_tree(tmp_path):
    copy = tmp_path / "copy"
    for sub in ("results", "paper_figs"):
        shutil.copytree(ROOT / sub, copy / sub)
    assert compare_results(ROOT, copy).identical
    # one changed cell, one changed figure, one table not produced, one table not committed
    t2 = copy / "results/tables/table2.csv"
    lines = t2.read_text().splitlines()
    cells = lines[1].split(",")
    cells[2] = "9.99"
    t2.write_text("\n".join([lines[0], ",".join(cells), *lines[2:]]) + "\n")
    png = copy / "paper_figs/fig11.png"
    png.write_bytes(png.read_bytes() + b"\0")
    (copy / "results/tables/table1.csv").unlink()
    (copy / "results/tables/extra.csv").write_text("a\n1\n")
    result = compare_results(ROOT, copy)
    assert not result.identical
    (cell,) = result.cells
    assert cell.table == "results/tables/table2.csv" and cell.column == "max_error_kN" and cell.produced == "9.99"
    assert cell.row == f"signal={cells[0]}, controller={cells[1]}"
    assert result.differing == ["paper_figs/fig11.png"]
    assert result.only_committed == ["results/tables/table1.csv"]
    assert result.only_produced == ["results/tables/extra.csv"]
    text = result.report()
    assert "1 table cell(s) differ" in text and "max_error_kN" in text and "9.99" in text
    assert "files that differ (bytes): paper_figs/fig11.png" in text


def test_a_training_time_is_not_compared_and_a_study_table_only_on_request(tmp_path):
    a = _csv(tmp_path / "a/results/tables/model_structures.csv", "family,nrmse,training_time_s\nnarx,0.1,3.2\n")
    b = _csv(tmp_path / "b/results/tables/model_structures.csv", "family,nrmse,training_time_s\nnarx,0.1,4.9\n")
    assert diff_tables(a, b) == []
    rel = "results/tables/model_structures.csv"
    assert compare_results(a.parents[2], b.parents[2], only=[rel]).identical
    b.write_text("family,nrmse,training_time_s\nnarx,0.2,4.9\n")
    (change,) = compare_results(a.parents[2], b.parents[2], only=[rel]).cells
    assert (change.column, change.committed, change.produced) == ("nrmse", "0.1", "0.2")
    assert compare_results(a.parents[2], b.parents[2]).identical  # a default run does not produce it
    b.unlink()
    assert compare_results(a.parents[2], b.parents[2], only=[rel]).only_committed == [rel]
