"""docs/results/: each Markdown table is exactly what `hand report REPORT --from NAME_REPORT.json`
prints from the JSON beside it (what `make results` writes), so the README's figures cannot drift
from the data they quote."""
from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.errors import HandError

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
TABLES = sorted(RESULTS.glob("*.md"))


def test_every_result_has_its_json_and_its_table():
    assert TABLES, RESULTS
    assert sorted(p.stem for p in RESULTS.glob("*.json")) == [p.stem for p in TABLES]


@pytest.mark.parametrize("md", TABLES, ids=[p.stem for p in TABLES])
def test_table_is_what_the_command_prints_from_its_json(md, capsys):
    from pipeline.cli.main import main

    report = md.stem.rsplit("_", 1)[-1]  # benchmark_policy.md -> policy
    assert report in ("tracking", "retrieval", "policy"), f"{md.name}: name it NAME_<report>.md"
    assert main(["report", report, "--from", str(md.with_suffix(".json"))]) == 0
    out, err = capsys.readouterr()
    assert out == md.read_text(), f"{md.name} is stale. Fix: make results"
    assert err == ""  # it reads no config and no store


def test_from_names_a_missing_or_foreign_json(tmp_path):
    from pipeline.cli.report import render

    with pytest.raises(HandError, match="not found"):
        render("policy", str(tmp_path / "nope.json"))
    (tmp_path / "x.json").write_text('{"k": 25}')
    with pytest.raises(HandError, match="not a policy report's JSON"):
        render("policy", str(tmp_path / "x.json"))


def _tables(text: str) -> list[str]:
    """The Markdown tables of ``text``: runs of lines starting with '|'."""
    out, cur = [], []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            cur.append(line)
        elif cur:
            out.append("\n".join(cur))
            cur = []
    return out


@pytest.mark.parametrize("md", TABLES, ids=[p.stem for p in TABLES])
def test_readme_quotes_each_result_table_as_it_is(md):
    """A table the README quotes (its header line is there) is quoted whole and current; a results file
    whose tables the README does not all quote (the demo-swap tables) is linked from it instead."""
    readme = (RESULTS.parents[1] / "README.md").read_text()
    tables = _tables(md.read_text())
    for table in tables:
        if table.splitlines()[0] in readme.splitlines():
            assert table in readme, f"README.md quotes an old {md.name} table. Fix: paste the new one from {md}"
    if not all(t in readme for t in tables):
        assert f"docs/results/{md.name}" in readme, f"README.md neither quotes every table of {md.name} nor links it"
    assert any(t in readme for t in tables), f"README.md quotes no table of {md.name}"
