"""The report: Table I / II values, the Figures 4-10 data and the HTML page, on synthetic inputs."""
import os

import matplotlib.image
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.report import html as report_html
from ThreePlanesWorkbench.report import plots, tables


def _errors(k, scale, seed):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(k, 6)) * scale


def test_table_two_rms_in_micrometres_and_arcminutes():
    # x errors +3 um and -4 um: RMS = sqrt((9 + 16) / 2) um; phi +-1 arc-minute: RMS 1'.
    before = np.zeros((2, 6))
    before[:, 0] = [3.0, -4.0]
    before[:, 3] = [1.0, -1.0]
    after = before / 10
    rows = tables.table_two_rows(before, after)
    assert [r[0] for r in rows] == ["x", "y", "z", "phi", "theta", "psi"]
    assert [r[1] for r in rows] == ["um", "um", "um", "'", "'", "'"]
    assert rows[0][2] == pytest.approx(np.sqrt(12.5), rel=1e-12)
    assert rows[0][3] == pytest.approx(np.sqrt(12.5) / 10, rel=1e-12)
    assert rows[3][2] == pytest.approx(1.0, rel=1e-12)
    assert rows[1][2] == 0.0
    text = tables.format_text_table(tables.table_two_cells(rows))
    assert "3.5355" in text and "0.3536" in text


def test_rms_refuses_empty_errors():
    with pytest.raises(ValueError):
        tables.rms(np.zeros((0, 6)))


def test_table_one_lists_every_parameter_of_the_chosen_links():
    nominal = default_nominal()
    identified = nominal.copy()
    identified.B[3, 1] += 0.25
    identified.l[3] -= 0.125
    truth = nominal.copy()
    truth.B[3, 1] += 0.2
    std = np.arange(60) * 1e-4
    rows = tables.table_one_rows(nominal, identified, std=std, truth=truth, links=[4])
    assert [r[1] for r in rows] == ["Px", "Py", "Pz", "Bx", "By", "Bz", "ux", "uy", "uz", "l"]
    by_name = {r[1]: r for r in rows}
    assert by_name["By"][2] == nominal.B[3, 1] and by_name["By"][3] == nominal.B[3, 1] + 0.25
    assert by_name["By"][5] == truth.B[3, 1]
    assert by_name["l"][4] == pytest.approx(std[39])  # link 4's l is entry 3*10 + 9
    cells = tables.table_one_cells(rows)
    assert cells[0] == ["link", "parameter", "nominal", "identified", "std", "truth",
                        "identified - truth"]
    assert cells[5][1] == "B4y" and cells[10][1] == "l4"
    assert cells[5][6] == "+0.05000"
    assert len(tables.table_one_rows(nominal, identified)) == 60
    assert tables.table_one_cells(tables.table_one_rows(nominal, identified))[0] == [
        "link", "parameter", "nominal", "identified"]


def test_figures_plot_the_errors_in_report_units():
    before, after = _errors(7, 50.0, 1), _errors(7, 5.0, 2)
    by_name = {spec[0]: spec for spec in plots.FIGURES}
    fig = plots.make_figure(by_name["fig04_position_before.png"], before, after)
    lines = [ln for ln in fig.axes[0].get_lines() if ln.get_label() in ("x", "y", "z")]
    assert [ln.get_label() for ln in lines] == ["x", "y", "z"]
    for c, line in enumerate(lines):
        np.testing.assert_allclose(line.get_ydata(), before[:, c])
        np.testing.assert_array_equal(line.get_xdata(), np.arange(1, 8))
    fig = plots.make_figure(by_name["fig10_phi_before_after.png"], before, after,
                            pose_numbers=np.arange(21, 28))
    labelled = {ln.get_label(): ln for ln in fig.axes[0].get_lines()}
    np.testing.assert_allclose(labelled["phi before"].get_ydata(), before[:, 3])
    np.testing.assert_allclose(labelled["phi after"].get_ydata(), after[:, 3])
    np.testing.assert_array_equal(labelled["phi after"].get_xdata(), np.arange(21, 28))
    assert fig.axes[0].get_ylabel() == "error (arc-minutes)"


def test_write_report_writes_the_page_and_seven_pngs(tmp_path):
    nominal = default_nominal()
    identified = nominal.copy()
    identified.P[0, 0] += 0.01
    before, after = _errors(5, 100.0, 3), _errors(5, 10.0, 4)
    data = report_html.ReportData(nominal, identified, before, after, std=np.full(60, 1e-3),
                                  method="seed", summary={"residual RMS": "1.0 um"})
    page = report_html.write_report(str(tmp_path), data)
    assert os.path.basename(page) == "report.html"
    text = open(page, encoding="utf-8").read()
    for name, title, _, _ in plots.FIGURES:
        path = tmp_path / name
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert matplotlib.image.imread(str(path)).shape[:2] == (360, 640)
        assert f'src="{name}"' in text and title in text
    rms_x = tables.rms(before)[0]
    assert f"{rms_x:.4f}" in text
    assert "residual RMS" in text and "seed" in text
    assert "<caption>Table I." in text and "<caption>Table II." in text
    assert not [n for n in os.listdir(tmp_path) if n.startswith(".tmp-")]
    terminal = report_html.text_tables(data)
    assert terminal.startswith("Table I.") and "Table II." in terminal
    assert f"{rms_x:.4f}" in terminal


def test_mismatched_error_sets_write_nothing(tmp_path):
    nominal = default_nominal()
    data = report_html.ReportData(nominal, nominal, np.zeros((5, 6)), np.zeros((4, 6)))
    with pytest.raises(ValueError):
        report_html.write_report(str(tmp_path), data)
    assert os.listdir(tmp_path) == []


def test_plotting_leaves_the_process_backend_alone(tmp_path):
    """FreeCAD's GUI and the user's own plots keep their matplotlib backend."""
    import subprocess
    import sys
    code = ("import matplotlib; matplotlib.use('svg'); import numpy as np; "
            "from ThreePlanesWorkbench.report import plots; "
            "plots.plot_pose_errors(np.ones((3, 6)), np.zeros((3, 6)), %r); "
            "print(matplotlib.get_backend())" % str(tmp_path))
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=root, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "svg"
    assert len(list(tmp_path.glob("fig*.png"))) == len(plots.FIGURES)
