"""Studies that lose nothing (issue 17): a dead worker costs only its own
variant, rows are written as they finish, a rerun resumes from the file,
Ctrl-C keeps what is done."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import netsim
from components import Atmosphere, Orifice, Reservoir
from netsim.metrics import Metric

pytest.importorskip("pandas")

AREAS = [k * 1e-6 for k in range(1, 9)]


def _blowdown():
    net = netsim.Network("blowdown")
    net.add(Reservoir("tank", volume=1e-3, pressure=800e3, thermal="isothermal"))
    net.add(Orifice("hole", area=10e-6))
    net.add(Atmosphere("atm"))
    net.connect("tank.port", "hole.a")
    net.connect("hole.b", "atm.port")
    return net


class FinalPressure(Metric):
    """The tank's last pressure; kills its own process (SIGKILL: a segfault
    or the out-of-memory killer) the first time it runs at all (``marker``
    absent) and every time for the area ``guilty``."""

    def __init__(self, marker=None, guilty=None, interrupt_after=None, count=None):
        self.marker, self.guilty, self.interrupt_after, self.count = marker, guilty, interrupt_after, count

    def __call__(self, res, network=None):
        if self.count is not None:
            self.count.append(1)
            if self.interrupt_after is not None and len(self.count) > self.interrupt_after:
                raise KeyboardInterrupt
        if self.guilty is not None and network["hole"].params.area == self.guilty:
            os.kill(os.getpid(), signal.SIGKILL)
        if self.marker is not None and not os.path.exists(self.marker):
            open(self.marker, "w").close()
            os.kill(os.getpid(), signal.SIGKILL)
        return float(res["tank.p"][-1])


def _study(metric):
    return netsim.Study(base=_blowdown(), variants=netsim.grid({"hole.area": AREAS}), t_end=0.2,
                        output_step=0.01, metrics={"p": metric})


@pytest.fixture(scope="module")
def reference():
    return _study(FinalPressure()).run(executor="serial", progress=False)


def test_a_killed_worker_costs_only_its_own_variant(tmp_path, reference):
    """Local executor, 2 workers: the first variant to run is SIGKILLed once
    (an innocent victim: it is retried on a fresh process and succeeds) and
    the variant with area AREAS[5] kills its worker every time (after
    ``tries=3`` deaths it alone is marked ``WorkerDied``). Every other row
    has exactly the serial numbers; before, one dead process failed every
    pending variant with BrokenProcessPool."""
    metric = FinalPressure(marker=str(tmp_path / "killed_once"), guilty=AREAS[5])
    df = _study(metric).run(executor="local", workers=2, progress=False, tries=3)
    assert os.path.exists(tmp_path / "killed_once")
    errors = list(df["error"])
    assert errors[5].startswith("WorkerDied") and "3 times" in errors[5]
    assert all(e == "" for k, e in enumerate(errors) if k != 5), errors
    ok = [k for k in range(len(AREAS)) if k != 5]
    assert np.array_equal(df["p"].to_numpy()[ok], reference["p"].to_numpy()[ok])


def test_dask_a_killed_worker_costs_only_its_own_variant(tmp_path, reference):
    """The same on a dask LocalCluster (the nanny restarts the worker; the
    scheduler retries the task, KilledWorker after its allowed failures)."""
    pytest.importorskip("dask.distributed")
    metric = FinalPressure(marker=str(tmp_path / "killed_once"))
    study = netsim.Study(base=_blowdown(), variants=netsim.grid({"hole.area": AREAS[:4]}), t_end=0.2,
                         output_step=0.01, metrics={"p": metric})
    df = study.run(executor="dask", workers=1, progress=False)
    assert os.path.exists(tmp_path / "killed_once")
    assert all(e == "" for e in df["error"]), list(df["error"])
    assert np.array_equal(df["p"].to_numpy(), reference["p"].to_numpy()[:4])


def test_an_interrupted_study_keeps_its_rows_and_resumes_from_its_file(tmp_path, reference):
    """A KeyboardInterrupt (Ctrl-C) after 3 variants: it propagates,
    ``study.table`` has the 3 finished rows and 'not run (interrupted)' for
    the others, the CSV has the 3 rows. The rerun on the same file runs only
    the 5 missing variants and returns the serial table."""
    path = tmp_path / "rows.csv"
    count: list = []
    study = _study(FinalPressure(interrupt_after=3, count=count))
    with pytest.raises(KeyboardInterrupt):
        study.run(executor="serial", progress=False, path=path)
    assert list(study.table["error"][:3]) == ["", "", ""]
    assert all(e == netsim.study.INTERRUPTED for e in study.table["error"][3:])
    assert len(path.read_text().splitlines()) == 1 + 3
    count.clear()
    again = _study(FinalPressure(count=count))
    df = again.run(executor="serial", progress=False, path=path)
    assert len(count) == len(AREAS) - 3
    assert np.array_equal(df["p"].to_numpy(), reference["p"].to_numpy())
    assert len(path.read_text().splitlines()) == 1 + len(AREAS)
    # a file of another study is refused, not mixed in
    other = netsim.Study(base=_blowdown(), variants=netsim.grid({"tank.volume": [1e-3]}), t_end=0.2,
                         metrics={"p": FinalPressure()})
    with pytest.raises(netsim.InputError, match="columns"):
        other.run(executor="serial", progress=False, path=path)


def test_ctrl_c_on_the_local_executor_keeps_the_finished_rows(tmp_path):
    """A real SIGINT to a process running a local-executor study: the workers
    are stopped, the KeyboardInterrupt reaches the script, ``study.table``
    and the CSV hold the same finished rows (at least 2, at most all)."""
    path = tmp_path / "rows.csv"
    script = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {os.getcwd()!r})
        import netsim
        sys.path.insert(0, {os.path.dirname(__file__)!r})
        from test_study_reliability import _blowdown, AREAS
        def slow(res):
            time.sleep(1.0)  # long enough that the SIGINT, sent after 2 rows, lands mid-study under load
            return float(res["tank.p"][-1])
        study = netsim.Study(base=_blowdown(), variants=netsim.grid({{"hole.area": AREAS * 4}}), t_end=0.2,
                             output_step=0.01, metrics={{"p": slow}})
        try:
            study.run(executor="local", workers=2, progress=False, path={str(path)!r})
        except KeyboardInterrupt:
            print("DONE", int((study.table["error"] == "").sum()))
    """)
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    # -u: DONE reaches the pipe when printed, not at the interpreter's exit (where a flush could be lost)
    proc = subprocess.Popen([sys.executable, "-u", "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)
    t0 = time.time()
    while time.time() - t0 < 60:
        if path.exists() and len(path.read_text().splitlines()) >= 3:
            break
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert "DONE" in out, (proc.returncode, out, err[-3000:])  # the exit code and stderr say where the interrupt went
    done = int(out.split("DONE")[1])
    rows = len(path.read_text().splitlines()) - 1
    assert 2 <= done == rows < 4 * len(AREAS)
