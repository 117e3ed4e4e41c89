"""The examples run, and the documentation site's pages, figures and API modules exist."""

from __future__ import annotations

import importlib
import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"


def test_tutorial_notebook_executes_with_its_figures(tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    monkeypatch.setenv("STMPC_CACHE_DIR", str(tmp_path / "cache"))  # the kernel inherits it
    notebook = nbformat.read(ROOT / "examples" / "tutorial.ipynb", as_version=4)
    client = nbclient.NotebookClient(notebook, timeout=180, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "optimal cost 0.932803 robustness 0.1500" in text  # DESIGN.md §4 reference value
    assert "every piece inside its feasible set: True" in text
    assert "satisfied 100%" in text
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 2


@pytest.mark.slow
def test_dask_sweep_example_matches_the_serial_sweep(tmp_path, monkeypatch, capsys):
    pytest.importorskip("distributed")
    monkeypatch.setenv("STMPC_CACHE_DIR", str(tmp_path / "cache"))
    assert _example("dask_sweep").main(["--runs", "2"]) == 0
    assert "records identical to the serial sweep: True" in capsys.readouterr().out


def _nav_pages() -> set[str]:
    text = (ROOT / "mkdocs.yml").read_text()
    return set(re.findall(r"([\w/-]+\.md)\s*$", text, flags=re.M))


def test_every_docs_page_is_in_the_nav_and_every_image_exists():
    pages = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md")}
    assert pages == _nav_pages()
    for page in pages:
        text = (DOCS / page).read_text()
        images = re.findall(r"!\[[^\]\n]*\]\(([^)\n]+)\)", text)  # Markdown: one line each
        assert len(images) == text.count("!["), page
        for image in images:
            assert (DOCS / page).parent.joinpath(image).is_file(), (page, image)


def test_every_api_page_names_an_importable_module():
    modules = [m for page in (DOCS / "api").glob("*.md")
               for m in re.findall(r"^::: ([\w.]+)", page.read_text(), flags=re.M)]
    assert len(modules) >= 15
    for name in modules:
        importlib.import_module(name)


def _example(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}",
                                                  ROOT / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_stepwise_drone_example_satisfies_the_task(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("STMPC_CACHE_DIR", str(tmp_path / "cache"))
    assert _example("stepwise_drone").main(["--seed", "3"]) == 0
    out = capsys.readouterr().out
    assert "(satisfied)" in out and out.count("measure x") < 20


def test_drag_example_reports_the_unmodelled_plant(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("STMPC_CACHE_DIR", str(tmp_path / "cache"))
    assert _example("drone_with_drag").main(["--runs", "3", "--drag", "0.05"]) == 0
    out = capsys.readouterr().out
    assert "3 runs saw a measurement outside the beliefs" in out


@pytest.mark.slow
def test_double_integrator_example_satisfies_every_run(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("STMPC_CACHE_DIR", str(tmp_path / "cache"))
    assert _example("double_integrator_3d").main(["--runs", "2"]) == 0
    out = capsys.readouterr().out
    assert "self-triggered" in out and "satisfied 100%" in out


def test_reference_tracking_example(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("STMPC_CACHE_DIR", str(tmp_path / "cache"))
    assert _example("reference_tracking").main(["--runs", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and all("2/2 satisfied" in line for line in lines)
    final = [float(line.split("final |z_T - r| ")[1].split(",")[0]) for line in lines]
    assert final[1] < final[0]
