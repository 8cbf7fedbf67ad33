"""What ``slipplan`` prints and how it ends: one line per run, resume after Ctrl-C, strict exit codes."""

import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from slipplan.app import cli, console
from slipplan.app.config import run_id
from tests.conftest import REPO, paper_spec

BIN = Path(sys.executable).parent
QUICK = ("planner.max_iter=2", "n_output=11")
#: A target on ice 50 m away: the planner finds it out of reach before its first iteration.
INFEASIBLE = ("experiment=fig3", "surface=ice", "scenario.target=[50,0,0]", "n_output=21")


def slipplan(*args, stdout=subprocess.PIPE, stderr=subprocess.PIPE):
    return subprocess.run([str(BIN / "slipplan"), *args], stdout=stdout, stderr=stderr, text=True)


def lines(text: str) -> list[str]:
    return text.strip().splitlines()


def snapshot(run_dir: Path) -> dict:
    """{name: (bytes, mtime_ns)} of every file of a run directory."""
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(run_dir.iterdir())}


@pytest.fixture
def session(monkeypatch):
    """A fresh console session: the runs this process reported, and the command's switches."""
    monkeypatch.setattr(console, "SESSION", console.Session())
    return console.SESSION


@pytest.fixture
def terminal(caplog, monkeypatch):
    """stdout a pipe (as a terminal's or ``| less``), with the handler Hydra's job logging puts on it.

    Yields a function that makes the pipe sys.stdout (pytest's capture sets its own as the test
    starts) and then returns the lines printed since its last call.
    """
    caplog.set_level(logging.INFO)
    read_fd, write_fd = os.pipe()
    os.set_blocking(read_fd, False)
    stream = os.fdopen(write_fd, "w")
    handler = logging.StreamHandler(stream)
    logging.getLogger().addHandler(handler)

    def printed() -> list[str]:
        monkeypatch.setattr(sys, "stdout", stream)
        stream.flush()
        chunks = []
        while True:
            try:
                chunks.append(os.read(read_fd, 1 << 16))
            except BlockingIOError:
                return lines(b"".join(chunks).decode())

    yield printed
    logging.getLogger().removeHandler(handler)
    stream.close()
    os.close(read_fd)


# --- in process: fast ------------------------------------------------------------------------------


def test_a_stored_sound_run_is_skipped_untouched_and_a_damaged_one_is_planned_again(tmp_path, session):
    spec = paper_spec("fig3", *QUICK)
    cli.run_or_skip(spec, tmp_path)
    run_dir = tmp_path / spec.run_id
    before = snapshot(run_dir)
    cli.run_or_skip(spec, tmp_path)
    assert snapshot(run_dir) == before
    first, again = session.outcomes
    assert not first.skipped and again.skipped
    assert (again.run_id, again.status, again.iterations) == (first.run_id, first.status, first.iterations)
    (run_dir / "iterations.parquet").unlink()
    cli.run_or_skip(spec, tmp_path)
    assert not session.outcomes[-1].skipped and (run_dir / "iterations.parquet").is_file()


def test_a_multiruns_last_line_counts_the_runs_skipped_and_planned(session, tmp_path):
    ok = console.Outcome("a", "converged", 3, 1e-5, tmp_path / "a", "", skipped=True)
    session.outcomes += [ok, console.Outcome("b", "infeasible", 0, 50.0, tmp_path / "b", "far")]
    summary = tmp_path / "summary.parquet"
    assert console.summary_line(2, summary) == (
        f"slipplan: 2 runs, 1 stored and sound (skipped), 1 planned (1 converged, 1 infeasible); "
        f"their summary: {summary}"
    )
    assert "the summary of all 5 runs stored there" in console.summary_line(5, summary)


def test_a_single_run_prints_one_line_by_default_and_every_iteration_with_verbose(
    tmp_path, session, terminal
):
    spec = paper_spec("fig3", *QUICK)
    terminal()
    console.set_console(verbose=False)
    cli.execute(spec, tmp_path / "quiet")
    quiet = terminal()
    assert len(quiet) <= 3 and quiet[0].startswith(f"{spec.run_id}: max_iterations, 3 iterations, |0e| = ")
    assert quiet[0].endswith(f"stored -> {tmp_path / 'quiet' / spec.run_id}")
    console.set_console(verbose=True)
    cli.execute(spec, tmp_path / "verbose")
    assert sum(line.startswith("k=") for line in terminal()) == 3  # k = 0, 1, 2


def test_strict_exits_3_in_one_line_unless_every_run_converged(session, capsys, tmp_path):
    session.outcomes.append(console.Outcome("a", "converged", 3, 1e-5, tmp_path, ""))
    session.strict = True
    console.strict_exit()  # every run converged: no exit
    session.outcomes.append(console.Outcome("b", "infeasible", 0, 50.0, tmp_path, "far"))
    session.strict = False
    console.strict_exit()  # by default a stored run is a success, whatever its status
    session.strict = True
    with pytest.raises(SystemExit) as stop:
        console.strict_exit()
    assert stop.value.code == console.STRICT_EXIT
    assert lines(capsys.readouterr().err) == [
        "slipplan: strict: 1 of 2 runs did not converge (infeasible: 1)"
    ]


def test_the_console_switches_change_no_run_id_and_no_multirun_root():
    from slipplan.app.compose import compose_run

    plain = run_id(compose_run(["experiment=fig3"]))
    assert run_id(compose_run(["experiment=fig3", "strict=true", "verbose=true"])) == plain
    study = ["-m", "surface=snow,ice"]
    assert (
        cli.with_multirun_root(cli.with_own_flags([*study, "-v", "strict=true"]))[-1]
        == (cli.with_multirun_root(study)[-1])
    )
    assert cli.with_own_flags(["-v", "surface=snow"]) == ["verbose=true", "surface=snow"]


def test_the_install_demo_prints_one_plain_line(capsys):
    from slipplan.app import demo

    demo.main()
    (line,) = lines(capsys.readouterr().out)
    assert line.startswith("slipplan: numba kernels compiled and cached (") and "[" not in line


def test_make_clean_removes_the_report():
    clean = (REPO / "Makefile").read_text().split("\nclean:\n", 1)[1].splitlines()[0]
    assert "report.html" in clean.split()


# --- subprocesses: the command as a user runs it ---------------------------------------------------


@pytest.mark.e2e
def test_an_interrupted_multirun_ends_in_one_line_and_the_same_command_resumes(tmp_path):
    """Ctrl-C (SIGINT to the process group) once the first run is stored, then the same command."""
    # the first run converges in ~20 iterations of 50 % steps; the second, of 0.5 % steps, needs
    # ~1,800 (seconds of work): it is still running when the signal comes, also on a loaded machine
    runs = ["experiment=fig3", "planner.max_iter=5000", "n_output=11", f"output_root={tmp_path}"]
    args = ["-m", "planner.decay=[0.5,null],[0.005,null]", *runs]
    first = tmp_path / run_id(_compose("planner.decay=[0.5,null]", *runs[:-1]))
    proc = subprocess.Popen([str(BIN / "slipplan"), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)  # fmt: skip
    deadline = time.monotonic() + 120
    while not (first / "summary.parquet").exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    # the summary is the stored run's last file; the run is counted once the command has reported it,
    # a few statements later: the signal waits for that (the second run has seconds of work left)
    time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert lines(err)[-1] == "slipplan: interrupted; the same command resumes (1 run stored)"
    before = snapshot(first)
    again = slipplan(*args)
    assert again.returncode == 0, again.stderr
    assert snapshot(first) == before
    assert "2 runs, 1 stored and sound (skipped), 1 planned" in lines(again.stderr)[-1]
    assert f"{first.name}: converged" in again.stdout and "stored and sound (skipped)" in again.stdout


def _compose(*overrides):
    from slipplan.app.compose import compose_run

    return compose_run(list(overrides))


@pytest.mark.e2e
def test_a_finished_multirun_run_again_plans_nothing(tmp_path):
    args = ["-m", "experiment=fig3,fig4", *QUICK, f"output_root={tmp_path}"]
    assert slipplan(*args).returncode == 0
    before = {d.name: snapshot(d) for d in tmp_path.iterdir() if d.is_dir() and d.name != ".hydra"}
    again = slipplan(*args)
    assert {d: snapshot(tmp_path / d) for d in before} == before
    assert "2 runs, 2 stored and sound (skipped), 0 planned" in lines(again.stderr)[-1]


@pytest.mark.e2e
def test_a_single_run_prints_at_most_three_lines_to_a_pipe_or_a_file_every_iteration_with_verbose(
    tmp_path,
):
    res = slipplan("experiment=fig3", *QUICK, f"output_root={tmp_path / 'a'}")
    assert res.returncode == 0 and len(lines(res.stdout + res.stderr)) <= 3, res.stdout + res.stderr
    assert "k=" not in res.stdout
    verbose = slipplan("-v", "experiment=fig3", *QUICK, f"output_root={tmp_path / 'b'}")
    assert sum(line.startswith("k=") for line in lines(verbose.stdout)) == 3
    with open(tmp_path / "run.log", "w") as log_file:  # slipplan ... > run.log 2>&1
        slipplan("experiment=fig3", *QUICK, f"output_root={tmp_path / 'c'}", stdout=log_file, stderr=log_file)
    assert len(lines((tmp_path / "run.log").read_text())) <= 3


@pytest.mark.e2e
def test_an_infeasible_run_exits_0_by_default_and_3_with_strict(tmp_path):
    default = slipplan(*INFEASIBLE, f"output_root={tmp_path}")
    assert default.returncode == 0, default.stderr
    assert ": infeasible, 0 iterations" in default.stdout
    strict = slipplan(*INFEASIBLE, "strict=true", f"output_root={tmp_path}")
    assert strict.returncode == console.STRICT_EXIT
    assert lines(strict.stderr) == ["slipplan: strict: 1 of 1 runs did not converge (infeasible: 1)"]


def test_ctrl_c_that_hydra_reports_as_an_error_of_its_own_still_ends_as_interrupted(monkeypatch, capsys):
    """A SIGINT that lands in Hydra's compose of the next job can come out as an OmegaConf error and
    Hydra's exit 1; the recorded interrupt makes it exit 130 with the one line all the same."""

    def hydra_app():
        os.kill(os.getpid(), signal.SIGINT)  # the handler main() installed records it and raises

    def hydra_reports_it(*args):
        try:
            hydra_app()
        except KeyboardInterrupt:
            print("'NoneType' object has no attribute '_invalidate_flags_cache'", file=sys.stderr)
            raise SystemExit(1) from None

    monkeypatch.setattr(cli, "_preflight", lambda argv: None)
    monkeypatch.setattr(cli, "app", hydra_reports_it)
    monkeypatch.setattr(console, "SESSION", console.Session())
    monkeypatch.setattr(sys, "argv", ["slipplan", "experiment=fig3"])
    previous = signal.getsignal(signal.SIGINT)
    try:
        with pytest.raises(SystemExit) as stop:
            cli.main()
    finally:
        signal.signal(signal.SIGINT, previous)
    assert stop.value.code == console.INTERRUPTED_EXIT == 130
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("slipplan: interrupted;")


def test_after_ctrl_c_no_job_starts_and_no_cut_short_run_is_stored(tmp_path, monkeypatch):
    """Compiled code can turn a KeyboardInterrupt into an error of the job; the recorded interrupt stops
    the multirun at its next job and keeps the run it cut short from being stored."""
    spec = paper_spec("table3_2b", "planner.max_iter=1", "n_output=11")
    monkeypatch.setattr(console, "SESSION", console.Session(interrupted=True))
    with pytest.raises(KeyboardInterrupt):
        cli.execute(spec, tmp_path)
    assert not any(tmp_path.iterdir())
    with pytest.raises(KeyboardInterrupt):
        cli.app.__wrapped__(None)  # the job's body, as Hydra's launcher calls it for the next job
