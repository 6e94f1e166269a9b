"""`uavmon plot` and `sweep --plots`: one figure per dataset, swept parameter and planner, PNG and
SVG, from the tables alone; bad tables are one line, exit 2."""

import pytest
from sweep_kit import small_sweep_dir

from uavmon.cli.main import main
from uavmon.sweep.figures import write_sweep_figures
from uavmon.sweep.tables import CURVE_COLUMNS, RUN_COLUMNS, read_table


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    return small_sweep_dir(tmp_path_factory)


@pytest.mark.slow
def test_plot_writes_each_parameters_figure_as_png_and_svg(small, tmp_path, capsys):
    assert main(["plot", str(small / "runs.csv"), "--out", str(tmp_path / "figs")]) == 0
    printed = capsys.readouterr().out.split()
    names = sorted(p.rsplit("/", 1)[1] for p in printed)
    assert names == sorted(f"zebra_days_1_{param}_{planner}.{fmt}" for param in ("epsilon", "grid")
                           for planner in ("mdp", "tsp") for fmt in ("png", "svg"))
    for name in names:
        data = (tmp_path / "figs" / name).read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") if name.endswith(".png") else b"<svg" in data[:400]
    svg = (tmp_path / "figs" / "zebra_days_1_epsilon_mdp.svg").read_text()
    for text in ("simulation time (hours)", "cumulative VoI", "impact of ε", "grid 2×2", "ε = 0.5 (n = 2)"):
        assert text in svg, text


@pytest.mark.slow
def test_the_held_parameter_is_at_the_papers_setting_when_swept(small, tmp_path):
    runs = read_table(small / "runs.csv", RUN_COLUMNS)
    curves = read_table(small / "voi_curve.csv", CURVE_COLUMNS)
    # Pretend the sweep also had ε = 0.2: the grid figure must then hold ε there, not at 0.
    runs["epsilon"] = [0.2 if e == 0.5 else e for e in runs["epsilon"]]
    written = write_sweep_figures(runs, curves, tmp_path, formats=("svg",))
    grid_svg = next(p for p in written if p.name == "zebra_days_1_grid_mdp.svg").read_text()
    assert "ε 0.2" in grid_svg and "ε 0," not in grid_svg


@pytest.mark.slow
def test_sweep_plots_option_writes_into_the_sweep(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "--dataset", "zebra:days=1", "--hours", "3", "--param", "grid=2,3", "--runs", "1",
                 "--workers", "1", "--no-progress", "--out", str(out), "--plots"]) == 0
    assert "2 figures in" in capsys.readouterr().out
    names = sorted(p.name for p in (out / "plots").iterdir())
    assert names == ["zebra_days_1_grid.png", "zebra_days_1_grid.svg"]


def test_bad_tables_are_one_line_exit_2(small, tmp_path, capsys):
    not_table = tmp_path / "runs.csv"
    not_table.write_text("a,b\n1,2\n")
    lonely = tmp_path / "lonely"
    lonely.mkdir()
    (lonely / "runs.csv").write_bytes((small / "runs.csv").read_bytes())
    broken = tmp_path / "broken"
    broken.mkdir()
    text = (small / "runs.csv").read_text().splitlines()
    (broken / "runs.csv").write_text("\n".join([text[0], text[1].replace(",2x2,2,", ",2x2,two,"), *text[2:]]))
    (broken / "voi_curve.csv").write_bytes((small / "voi_curve.csv").read_bytes())
    cases = [
        ([str(tmp_path / "nowhere")], ["nowhere", "no such file"]),
        ([str(tmp_path)], ["column 'cell'"]),
        ([str(lonely)], ["voi_curve.csv"]),
        ([str(broken)], ["runs.csv:2", "'rows'", "'two'"]),
        ([str(small), "--format", "gif"], ["--format", "gif"]),
        ([str(small / "manifest.json")], [".csv or .parquet"]),
    ]
    for args, words in cases:
        assert main(["plot", *args, "--out", str(tmp_path / "figs")]) == 2, args
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and all(w in err[0] for w in words), (args, err)
