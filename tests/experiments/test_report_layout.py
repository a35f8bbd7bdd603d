"""How reports and summaries read: wide tables scroll inside their own box (the page never
scrolls sideways), the headings and footer say what they mean, and a sweep prints a compact
summary to the terminal while its files keep every column."""

from __future__ import annotations

import csv
from html.parser import HTMLParser

import pytest

from muacp.cli import main
from muacp.experiments.reporting.report import build_report
from muacp.experiments.reporting.terminal import compact_row, point_label, text_table, varying_keys


class _Tables(HTMLParser):
    """The class of the element around each ``<table>``, the page's ``<h2>`` texts and its
    footer text."""

    def __init__(self) -> None:
        super().__init__()
        self.stack: list[tuple[str, str]] = []
        self.table_parents: list[str] = []
        self.h2: list[str] = []
        self.footer = ""
        self._text_of: str | None = None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.table_parents.append(self.stack[-1][1] if self.stack else "")
        if tag in ("h2", "footer"):
            self._text_of = tag
            if tag == "h2":
                self.h2.append("")
        self.stack.append((tag, dict(attrs).get("class", "")))

    def handle_endtag(self, tag):
        while self.stack and self.stack.pop()[0] != tag:
            pass
        if tag == self._text_of:
            self._text_of = None

    def handle_data(self, data):
        if self._text_of == "h2":
            self.h2[-1] += data
        elif self._text_of == "footer":
            self.footer += data


def _parsed(page: str) -> _Tables:
    parser = _Tables()
    parser.feed(page)
    return parser


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("layout") / "run"
    args = ["run", "lane_change_3", "--steps", "2", "--no-figures", "--report", "--quiet"]
    assert main([*args, "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def sweep_folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("layout")
    sweep = root / "tiny.yaml"
    sweep.write_text(
        "name: tiny\nscenarios: [lane_change_3]\nmethods: [muacp, sem]\nruns: 1\nsteps: 2\n"
        "grid:\n  communication.sigma: [0.3, 1.0]\n"
    )
    return sweep, root / "out"


def test_every_table_of_a_run_report_scrolls_inside_its_box(run_folder):
    page = (run_folder / "report.html").read_text()
    parsed = _parsed(page)
    assert parsed.table_parents and set(parsed.table_parents) == {"wide"}
    assert ".wide { max-width: 100%; overflow-x: auto; }" in page


def test_run_report_headings_and_footer_name_the_scenario_and_the_writer(run_folder):
    parsed = _parsed((run_folder / "report.html").read_text())
    assert "Scenario: the scenario that ran" in parsed.h2
    assert not any(h.startswith("Scenario scenario") for h in parsed.h2)
    assert parsed.footer.endswith("by muacp run --report.")
    again = _parsed(build_report(run_folder))
    assert again.footer.endswith("by muacp report.")


def test_a_sweep_prints_a_compact_summary_and_keeps_every_column_in_its_files(sweep_folder, capsys):
    sweep, out = sweep_folder
    assert main(["experiment", str(sweep), "--quiet", "--out", str(out)]) == 0
    printed = capsys.readouterr().out.splitlines()
    header = next(line for line in printed if line.startswith("scenario"))
    assert header.split() == [
        "scenario",
        "method",
        "point",
        "success",
        "95%",
        "CI",
        "coll.",
        "nav",
        "[s]",
        "gap",
        "[m]",
        "backups",
    ]
    rows = printed[printed.index(header) + 2 : printed.index(header) + 6]
    assert sorted(r.split()[:3] for r in rows) == [
        ["lane_change_3", "muacp", "sigma=0.3"],
        ["lane_change_3", "muacp", "sigma=1.0"],
        ["lane_change_3", "sem", "sigma=0.3"],
        ["lane_change_3", "sem", "sigma=1.0"],
    ]
    assert max(len(line) for line in printed) <= 100
    with open(out / "summary.csv") as fh:
        assert len(next(csv.reader(fh))) >= 30  # the file keeps every column
    page = _parsed(build_report(out))
    assert set(page.table_parents) == {"wide"} and "Scenario: lane_change_3" in page.h2


def test_compact_row_counts_successes_and_failures_from_the_rates():
    row = {
        "scenario": "interaction_lidar",
        "method": "sem",
        "point": '{"planner.horizon": 30, "communication.sigma": 0.3}',
        "runs": "50",
        "success_rate": "0.58",
        "success_ci_low": "0.4418",
        "success_ci_high": "0.7067",
        "collisions": "4",
        "navigation_time": "7.571",
        "formation_time": "",
        "min_gap": "0.0",
        "backup_activations": "505",
    }
    assert compact_row(row) == {
        "scenario": "interaction_lidar",
        "method": "sem",
        "point": "horizon=30 sigma=0.3",
        "success": "29/50",
        "95% CI": "[0.44, 0.71]",
        "coll.": "4",
        "nav [s]": "7.57",
        "gap [m]": "0.00",
        "backups": "505",
    }


def test_point_labels_are_short_and_the_text_table_aligns():
    assert point_label("{}") == "-"
    long = point_label('{"perception.correlation_time": 1.0, "communication.sigma": 0.3}')
    assert len(long) == 24 and long.endswith("…")
    table = text_table([{"method": "muacp", "runs": "5"}, {"method": "sem", "runs": "10"}])
    assert table.splitlines() == ["method  runs", "------  ----", "muacp      5", "sem       10"]


def test_only_the_grid_keys_that_vary_are_shown_per_row():
    cells = [
        '{"communication.sigma": 0.3, "perception.correlation_time": 0}',
        '{"communication.sigma": 0.3, "perception.correlation_time": 1}',
    ]
    assert varying_keys(cells) == ("perception.correlation_time",)
    assert [point_label(c, varying_keys(cells)) for c in cells] == [
        "correlation_time=0",
        "correlation_time=1",
    ]


def _scroll_width(page, tmp_path) -> tuple[int, int]:
    """``document.documentElement.scrollWidth`` and the window's inner width of ``page`` in
    headless Chromium at 1400 px (a probe script added to a copy of the page)."""
    import re
    import shutil
    import subprocess

    probe = (
        "<script>document.title = 'W ' + document.documentElement.scrollWidth + ' ' + "
        "window.innerWidth;</script>"
    )
    copy = tmp_path / "probe.html"
    copy.write_text(page.replace("</body>", probe + "</body>"))
    command = [shutil.which("chromium") or shutil.which("chromium-browser"), "--headless"]
    command += ["--no-sandbox", "--disable-gpu", "--window-size=1400,900", "--dump-dom"]
    dom = subprocess.run(
        [*command, copy.as_uri()], capture_output=True, text=True, timeout=300
    ).stdout
    found = re.search(r"<title>W (\d+) (\d+)</title>", dom)
    assert found, dom[-2000:]
    return int(found.group(1)), int(found.group(2))


@pytest.mark.slow
@pytest.mark.skipif(
    not any(__import__("shutil").which(b) for b in ("chromium", "chromium-browser")),
    reason="needs a headless Chromium",
)
def test_reports_never_scroll_sideways_in_a_browser_at_1400_px(run_folder, sweep_folder, tmp_path):
    """Before the tables had their own boxes, a run report was 2675 px wide at 1400 px and a
    sweep report 4384 px."""
    sweep, out = sweep_folder
    if not (out / "summary.csv").is_file():
        assert main(["experiment", str(sweep), "--quiet", "--out", str(out)]) == 0
    for page in ((run_folder / "report.html").read_text(), build_report(out)):
        scroll, window = _scroll_width(page, tmp_path)
        assert window == 1400 and scroll <= window
