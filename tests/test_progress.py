"""Progress where it is shown: a bar on a terminal, a start and an end line per stage in a log."""
import io

from sysid import progress as pg


def test_in_a_log_each_stage_is_two_lines_and_no_carriage_return(monkeypatch):
    err = io.StringIO()  # not a terminal
    monkeypatch.setattr(pg.sys, "stderr", err)
    bar = pg.progress_bar(total=3, desc="ILC", unit="it", enabled=True, leave=False)
    for k in range(3):
        bar.update()
        bar.set_postfix(rms=f"{0.1 / (k + 1):.3g}")
    bar.close()
    bar.close()  # a second close writes nothing more
    assert list(pg.progress_bar(range(4), desc="sweep", unit="freq", enabled=True)) == [0, 1, 2, 3]
    lines = err.getvalue().splitlines()
    assert "\r" not in err.getvalue()
    assert lines[0] == "ILC: started (3 it)" and lines[1].startswith("ILC: 3/3 it in ") and lines[1].endswith(
        "s; rms=0.0333")
    assert lines[2] == "sweep: started (4 freq)" and lines[3].startswith("sweep: 4/4 freq in ")
    assert len(lines) == 4


def test_disabled_progress_writes_nothing_and_still_iterates(monkeypatch):
    err = io.StringIO()
    monkeypatch.setattr(pg.sys, "stderr", err)
    assert list(pg.progress_bar(range(3), desc="quiet", enabled=False)) == [0, 1, 2]
    assert err.getvalue() == ""
