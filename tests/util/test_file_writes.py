"""Files are written as well-kept tools write them: through links, directly to devices, atomically (issue 9)."""
import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import threading

from limits import ENV, assert_one_line_error, run_cli
from shoulderfire.util._io import write_text


def test_write_follows_a_symlink_and_keeps_the_mode(tmp_path):
    target = tmp_path / "real.json"
    target.write_text("old")
    os.chmod(target, 0o600)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    write_text(str(link), "new")
    assert link.is_symlink() and target.read_text() == "new"
    assert stat.S_IMODE(target.stat().st_mode) == 0o600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def test_devices_and_pipes_are_written_directly(tmp_path):
    write_text("/dev/null", "x")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    def read():
        with open(fifo) as fh:
            got.append(fh.read())

    reader = threading.Thread(target=read)
    reader.start()
    write_text(str(fifo), "through the pipe")
    reader.join(10)
    assert got == ["through the pipe"] and stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_cli_json_to_stdout_aliases():
    for alias in ("/proc/self/fd/1", "/dev/stdout", "-"):
        proc = run_cli("simulate", "--json", alias)
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout[proc.stdout.index("{"):])["status"] == "success"


def test_a_killed_write_leaves_no_temp_file_behind(tmp_path):
    out = tmp_path / "out.json"
    with subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import time
        from shoulderfire.util._io import atomic_path
        with atomic_path({str(out)!r}) as tmp:
            open(tmp, "w").write("partial")
            print("writing", flush=True)
            time.sleep(60)
    """)], stdout=subprocess.PIPE, text=True, env=ENV) as child:
        assert child.stdout.readline().strip() == "writing"
        child.send_signal(signal.SIGKILL)
        child.wait(10)
    assert any(p.name.startswith(".out.json") for p in tmp_path.iterdir())  # the killed writer's temp
    write_text(str(out), "done")
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"] and out.read_text() == "done"


def test_an_output_in_a_missing_folder_fails_before_computing(tmp_path):
    for option, name in (("--json", "x.json"), ("--csv", "x.csv"), ("--plot", "x.png")):
        proc = run_cli("montecarlo", "--n", "2000000", option, str(tmp_path / "nodir" / name), timeout=20)
        line = assert_one_line_error(proc)
        assert "does not exist" in line and option in line
