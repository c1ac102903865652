"""The headline tables of docs/results.md are the summary tool's output for the committed
summaries, not numbers typed by hand."""

import re
from pathlib import Path

from spiking_obs.runner.summary import load_summary, markdown_table

ROOT = Path(__file__).resolve().parents[2]
BLOCK = re.compile(r"<!-- summary: (\S+) -->\n(.*?)<!-- /summary -->", re.S)


def test_results_tables_are_generated_from_committed_summaries():
    blocks = BLOCK.findall((ROOT / "docs" / "results.md").read_text())
    assert blocks, "docs/results.md has no generated summary table"
    for directory, table in blocks:
        assert (ROOT / directory / "summary.json").is_file(), directory
        assert table == markdown_table(load_summary(ROOT / directory)), (
            f"docs/results.md table for {directory} differs from "
            f"`spiking-obs summary {directory} --markdown-table`")
