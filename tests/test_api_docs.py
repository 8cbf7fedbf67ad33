"""docs/api.md runs as printed, and the Python defaults are the config's: a task planned from Python
with the default options is the command's run of that objective."""

import contextlib
import io
import re
import tempfile
from pathlib import Path

import numpy as np
import pytest

from slipplan import EnergyTask, PlannerOptions, SlipModel, SlipTask
from slipplan.app.compose import compose_run, experiment_spec
from slipplan.app.config import ModelConf, to_run_spec
from slipplan.app.store import summary_frame
from slipplan.planning import plan
from slipplan.planning.objectives import DECAY1, TASKS, make_task

PAGE = Path(__file__).resolve().parents[1] / "docs" / "api.md"
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)


def examples(text: str) -> list[tuple[str, str | None]]:
    """Each ```python block of ``text`` and the ```text block right after it (None if the next is not one)."""
    fences = FENCE.findall(text)
    pairs = []
    for i, (lang, body) in enumerate(fences):
        if lang == "python":
            after = fences[i + 1] if i + 1 < len(fences) else ("", "")
            pairs.append((body, after[1] if after[0] == "text" else None))
    return pairs


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    """The page's python blocks run in order in one namespace: (namespace, [(printed, shown)])."""
    namespace: dict = {"__name__": "api_page"}
    outputs = []
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(tempfile, "tempdir", str(tmp_path_factory.mktemp("api_page")))
        for i, (code, shown) in enumerate(examples(PAGE.read_text())):
            printed = io.StringIO()
            with contextlib.redirect_stdout(printed):
                exec(compile(code, f"docs/api.md block {i}", "exec"), namespace)
            outputs.append((printed.getvalue(), shown))
    return namespace, outputs


def test_the_example_extraction_pairs_each_python_block_with_the_text_block_after_it():
    text = "a\n```python\nprint(1)\n```\n\n```text\n1\n```\n```python\nx = 2\n```\n```bash\nls\n```\n"
    assert examples(text) == [("print(1)\n", "1\n"), ("x = 2\n", None)]


def test_every_python_block_of_the_api_page_runs_and_prints_what_the_page_shows(page):
    _, outputs = page
    assert len(outputs) >= 8
    for printed, shown in outputs:
        assert printed.rstrip() == (shown or "").rstrip()


def test_the_pages_energy_task_is_the_clis_table3_1a_energy_run(page):
    namespace, _ = page
    spec = experiment_spec("table3_1a_energy")  # what `slipplan experiment=table3_1a_energy` plans and stores
    row = summary_frame(spec, plan(spec.problem, spec.options, n_output=spec.n_output)).iloc[0]
    energy = namespace["energy"]  # the page's problem, built in Python with EnergyTask() and PlannerOptions()
    assert energy.converged and np.array_equal(energy.lam, row["lambda"])
    printed = f"{energy.trajectory.integrals['energy_int']:.6f}"
    assert printed == f"{row['energy_int']:.6f}" and f" {printed}\n" in PAGE.read_text()


@pytest.mark.parametrize("objective", TASKS)  # a stack needs its objective.tasks
def test_an_objectives_decay_rate_and_energy_weight_are_the_same_in_python_and_in_the_config(objective):
    spec = to_run_spec(compose_run([f"objective={objective}"]))
    task = make_task(objective)
    assert spec.resolved["objective"]["decay1"] == DECAY1[objective] == getattr(task, "decay", 0.0)
    assert spec.options.decay == PlannerOptions().for_task(task).decay == (0.5, DECAY1[objective])
    assert EnergyTask().weight == SlipModel().energy_weight == tuple(ModelConf().energy_weight)


def test_default_options_run_a_task_with_its_papers_decay_rate_and_an_explicit_one_wins():
    assert PlannerOptions().decay == (0.5, None)
    assert PlannerOptions().for_task(EnergyTask()).decay == (0.5, 0.01)
    assert PlannerOptions().for_task(SlipTask()).decay == (0.5, 2.5)
    assert PlannerOptions().for_task(None).decay == (0.5, 0.0)
    assert PlannerOptions(decay=(0.4, 0.0)).for_task(SlipTask()).decay == (0.4, 0.0)


def test_experiment_spec_given_a_list_of_overrides_says_to_give_strings():
    from slipplan.app.compose import experiment_spec

    with pytest.raises(TypeError, match=r"experiment_spec\('fig4', 'key=value', \.\.\.\)"):
        experiment_spec("fig4", ["objective=obstacles"])
