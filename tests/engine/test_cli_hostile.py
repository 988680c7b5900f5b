"""Every command with hostile arguments: never a traceback.

Each option of each command of ``python3 -m ThreePlanesWorkbench`` (found from
the commands' own parsers, so a new option is covered by itself) is given
values a hostile or careless user would: huge, negative, NaN and infinite
numbers, numbers beyond a C int, empty and blank strings, ``-`` and values
that start with ``-``, missing files, folders, /dev/null, a binary file,
unicode, a newline, 5,000 characters. The rest of the command line is a
working one on a small simulated campaign. Flags are toggled.

The outcome must be one the SPEC allows (section 3): 0 done, 2 bad input
(``error:`` on stderr), and for ``robot`` also 1 (a controller, link or CMM
fault); never a traceback, a Python warning, or a message line of more than
1,000 characters. The engine commands run in-process (``cli_runner``); robot
and demo as processes.

The default run gives every option of the engine commands four of a core set
of values in turn (each value reaches every command) and samples robot and
demo (a second each, as processes): about half a minute;
``TP_HOSTILE=all`` runs every value for every option of every command (a long
hunt: several thousand runs).
"""

import importlib
import os
import random
import re
import select
import shutil
import signal
import subprocess
import sys
import tempfile

import pytest

from cli_runner import ROOT, run_cli
from ThreePlanesWorkbench import cli
from ThreePlanesWorkbench.cli.parser import CommandParser

FULL = os.environ.get("TP_HOSTILE") == "all"
#: What a run may end with, per command (SPEC.md section 3).
ALLOWED = {"robot": {0, 1, 2}}
DEFAULT_ALLOWED = {0, 2}
MAX_LINE = 1000
PYTHON_WARNING = re.compile(r"\.py:\d+: \w*Warning")

#: Values tried in the default run (every option of the engine commands).
CORE = ["nan", "-inf", "1e308", "-1", "99999999999999999999999", "", "-", "--out",
        "{missing}", "{folder}", "{garbage}", "é€😀", "x" * 5000]
#: Core values per option of the engine commands in the default run.
PER_OPTION = 4
#: ... and in the long hunt, besides.
MORE = ["inf", "-1e308", "0", "1e-320", "0x10", "1_0", " ", "--", "-x", "/dev/null",
        "{empty}", "a\nb", "1,2", ",,,,,", "1,2,3,4,5,nan", "-1:1", "5:-5", "0:0",
        "1e308,0,0,0,0,0", "nan,0,0,0,0,0", "alpha=X,beta=Y,gamma=Z", "alpha=,beta=,gamma=",
        "here", "twin:-1", "watch:{missing}", "ipp://127.0.0.1:1", "tpsim://?faults=drop@1",
        "socket://127.0.0.1:1", "{points}", "{nominal}", "-1e-9"]


def working_commands(d):
    """A command line that works for each command (and subcommand), on the campaign ``d``."""
    points, motors, nominal = f"{d}/sim/points.csv", f"{d}/sim/motors.csv", f"{d}/sim/nominal.json"
    poses = f"{d}/sim/true_poses.csv"
    return {
        "planes": ["planes", "--points", points, "--out", f"{d}/out/planes.csv"],
        "frames": ["frames", "--points", points, "--out", f"{d}/out/frames.csv"],
        "calibrate": ["calibrate", "--points", points, "--motors", motors, "--nominal", nominal,
                      "--out", f"{d}/out/r.json", "--method", "seed"],
        "ik": ["ik", "--params", nominal, "--poses", poses, "--out", f"{d}/out/m.csv"],
        "fk": ["fk", "--params", nominal, "--motors", motors, "--out", f"{d}/out/p.csv"],
        "plan": ["plan", "--nominal", nominal, "--count", "4", "--out", f"{d}/out/plan.csv",
                 "--candidates", "200", "--random-plans", "2"],
        "verify": ["verify", "--desired", poses, "--points", points],
        "simulate": ["simulate", "--out", f"{d}/out/twin", "--poses", "3"],
        "robot ports": ["robot", "ports"],
        "robot move": ["robot", "move", "--port", "tpsim://", "--params", nominal, "--pose",
                       "1,0,0,0,0,0"],
        "robot home": ["robot", "home", "--port", "tpsim://"],
        "robot session run": ["robot", "session", "run", "--port", "tpsim://", "--params",
                              nominal, "--poses", f"{d}/one_pose.csv", "--journal",
                              f"{d}/out/j.jsonl", "--cmm", "twin:0"],
        "robot session resume": ["robot", "session", "resume", "--port", "tpsim://",
                                 "--journal", f"{d}/journal.jsonl", "--cmm", "twin:0"],
        "robot session export": ["robot", "session", "export", "--journal",
                                 f"{d}/journal.jsonl", "--out", f"{d}/out/export"],
        "robot simulator": ["robot", "simulator"],
        "demo": ["demo", "--out", f"{d}/out/demo", "--poses", "10", "--verify", "2",
                 "--method", "seed"],
    }


def parser_of(name):
    """The parser of ``name`` ("robot session run"): the dispatcher's, followed down."""
    words = name.split()
    module = importlib.import_module(f"ThreePlanesWorkbench.cli.{cli.COMMANDS[words[0]][0]}")
    parser = CommandParser(prog=words[0])
    module.add_arguments(parser)
    for word in words[1:]:
        parser = parser.subcommands[word]
    return parser


def options_of(name):
    """``[(option, takes_value)]`` of the command ``name``, help left out."""
    return [(option, nargs != 0) for option, nargs in parser_of(name).long_options.items()
            if option != "--help"]


def with_option(argv, option, value):
    """``argv`` with ``option`` given ``value`` (replacing its value, or added)."""
    argv = list(argv)
    if option in argv:
        k = argv.index(option)
        end = k + 1
        while end < len(argv) and not argv[end].startswith("--"):
            end += 1
        if value is None:
            return argv[:k] + argv[end:]
        return argv[:k + 1] + [value] + argv[end:]
    return argv + ([option] if value is None else [option, value])


def cases():
    """``(command, option, value)`` of the run: see the module docstring."""
    sample = random.Random(19)
    out = []
    names = list(working_commands("d"))
    turn = 0
    for name in names:
        process = name.split()[0] in ("robot", "demo")
        for option, takes_value in options_of(name):
            if not takes_value:
                out.append((name, option, None))
                continue
            if FULL:
                chosen = CORE + MORE
            elif process:
                chosen = []
            else:  # PER_OPTION core values, in turn: every one is given to every command
                chosen = [CORE[(turn + j) % len(CORE)] for j in range(PER_OPTION)]
                turn += PER_OPTION
            out += [(name, option, v) for v in chosen]
        if not FULL and process:
            pairs = [(o, v) for o, t in options_of(name) if t for v in CORE]
            out += [(name, o, v) for o, v in sample.sample(pairs, min(3, len(pairs)))]
    return out


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    d = tmp_path_factory.mktemp("hostile")
    done = run_cli("simulate", "--out", d / "sim", "--poses", "10")
    assert done.returncode == 0, done.stderr
    (d / "garbage.bin").write_bytes(bytes(range(256)) * 8)
    (d / "empty.txt").write_bytes(b"")
    (d / "folder").mkdir()
    rows = open(d / "sim" / "true_poses.csv").read().splitlines()
    (d / "one_pose.csv").write_text("\n".join(rows[:2]) + "\n")
    done = run_cli("robot", "session", "run", "--port", "tpsim://", "--params",
                   d / "sim" / "nominal.json", "--poses", d / "one_pose.csv", "--journal",
                   d / "journal.jsonl", "--cmm", "twin:0")
    assert done.returncode == 0, done.stderr
    return d


def fill(value, d):
    return value if value is None else value.format(
        missing=f"{d}/missing/dir/f", folder=f"{d}/folder", garbage=f"{d}/garbage.bin",
        empty=f"{d}/empty.txt", points=f"{d}/sim/points.csv",
        nominal=f"{d}/sim/nominal.json")


def run_hostile(argv, cwd, name):
    if name == "robot simulator":
        return run_serving(argv, cwd)
    return run_cli(*argv, cwd=cwd, timeout=120)


def run_serving(argv, cwd, wait_s=120):
    """``robot simulator``, which serves until stopped: its first line on stdout (the
    port) says it started, whatever the machine's load; it is then stopped with SIGTERM,
    and its status and stderr are what it said up to then. A process that ends without
    that line is a refusal (or a crash) whose status and stderr are checked as any."""
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    with tempfile.TemporaryFile("w+") as err:
        process = subprocess.Popen([sys.executable, "-m", "ThreePlanesWorkbench", *argv],
                                   cwd=cwd, stdout=subprocess.PIPE, stderr=err, text=True,
                                   env=env)
        try:
            ready, _, _ = select.select([process.stdout], [], [], wait_s)
            assert ready, f"{argv!r}: neither served nor ended in {wait_s} s"
            if process.stdout.readline():  # the port: it serves
                process.send_signal(signal.SIGTERM)
            status = process.wait(wait_s)
        finally:
            if process.poll() is None:
                process.kill()
                process.wait()
            process.stdout.close()
        err.seek(0)
        return subprocess.CompletedProcess(argv, status, "", err.read())


def case_id(case):
    name, option, value = case
    shown = "flag" if value is None else value if len(value) < 30 else f"{value[:5]}*{len(value)}"
    return f"{name}|{option}|{shown!r}"


def own_copy(campaign, tmp_path):
    """The campaign's files copied for one test: a hostile value may name one as the
    output of a command that does not read it (``robot home --log nominal.json`` appends
    to it, as asked), and no later test may see it changed."""
    d = tmp_path / "in"
    shutil.copytree(campaign, d, ignore=shutil.ignore_patterns("out"))
    return d


@pytest.mark.parametrize("name, option, value", cases(), ids=[case_id(c) for c in cases()])
def test_hostile_argument(campaign, tmp_path, name, option, value):
    d = own_copy(campaign, tmp_path)
    base = working_commands(d)[name]
    base = [a.replace(f"{d}/out", str(tmp_path)) for a in base]
    argv = with_option(base, option, fill(value, d)) if value is not None else (
        with_option(base, option, None) if option in base else base + [option])
    done = run_hostile(argv, tmp_path, name)
    said = f"{argv!r}\nstatus {done.returncode}\nstderr:\n{done.stderr[-3000:]}"
    assert "Traceback" not in done.stderr, said
    assert not PYTHON_WARNING.search(done.stderr), said
    assert done.returncode in ALLOWED.get(name.split()[0], DEFAULT_ALLOWED), said
    # A file named by a long path is named whole; nothing else is long.
    named = [a for a in argv if len(a) > 100]
    for line in done.stderr.splitlines():
        for a in named:
            line = line.replace(a, "<argument>")
        assert len(line) <= MAX_LINE, said
    if done.returncode == 2:
        lines = done.stderr.splitlines()
        assert any(line.startswith("error: ") for line in lines), said
        if name.split()[0] != "robot":  # one line, as SPEC section 3 says (robot logs too)
            assert len(lines) == 1, said


def test_every_command_is_covered():
    names = {n.split()[0] for n in working_commands("d")}
    assert names == set(cli.COMMANDS)
    robot = parser_of("robot")
    assert {f"robot {s}" for s in robot.subcommands if s != "session"} | {
        f"robot session {s}" for s in robot.subcommands["session"].subcommands} == {
        n for n in working_commands("d") if n.startswith("robot")}


@pytest.mark.parametrize("name", list(working_commands("d")))
def test_the_working_commands_work(campaign, tmp_path, name):
    if name in ("robot simulator", "demo", "robot session resume") and not FULL:
        pytest.skip("long (TP_HOSTILE=all runs it)")
    d = own_copy(campaign, tmp_path)
    argv = [a.replace(f"{d}/out", str(tmp_path)) for a in working_commands(d)[name]]
    done = run_hostile(argv, tmp_path, name)
    if done is not None:
        assert done.returncode == 0, (argv, done.stderr)
