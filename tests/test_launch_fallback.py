"""The fallback `ros2 launch` reads a YAML launch file as launch/launch_ros (Jazzy) do,
or refuses it with the file, the line and the key: synthetic files, resolved without
starting anything, and two run for real."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import pytest
from conftest import REPO
from gso_ros2cli.common import CliError  # (pytest.ini: pythonpath)
from gso_ros2cli.launch import Scope, collect
from rosproc import ros_env

pytestmark = pytest.mark.light  # one process at a time (conftest: may run beside solo tests)


def resolve(tmp_path, text: str, **cli) -> list[dict]:
    path = tmp_path / "test.launch.yaml"
    path.write_text(text)
    entities: list = []
    collect(str(path), Scope(dict(cli), dict(os.environ)), entities)
    return entities


def test_if_unless_let_and_nested_substitutions_decide_what_runs(tmp_path):
    text = """
launch:
- arg: {name: show, default: "true"}
- arg: {name: who, default: "$(env GSO_NOBODY_SET_THIS world)"}
- let: {name: greeting, value: "hello-$(var who)-$(eval '2*21')"}
- executable: {cmd: "echo $(var greeting)", name: shown, if: $(var show)}
- executable: {cmd: "echo hidden", name: hidden, unless: $(var show)}
- executable: {cmd: "echo not", name: negated, if: $(not $(var show))}
"""
    ents = resolve(tmp_path, text)
    assert [e["name"] for e in ents] == ["shown"]
    assert ents[0]["cmd"] == ["echo", "hello-world-42"]
    ents = resolve(tmp_path, text, show="False", who="you")
    assert [e["name"] for e in ents] == ["hidden", "negated"]
    with pytest.raises(CliError, match="test.launch.yaml:6: condition value 'yes'"):
        resolve(tmp_path, text, show="yes")


def test_a_scoped_group_keeps_its_let_and_namespace_inside(tmp_path):
    text = """
launch:
- let: {name: x, value: outer}
- group:
    children:
    - push-ros-namespace: {namespace: robot1}
    - let: {name: x, value: inner}
    - node: {pkg: gso_controller, exec: homeokinetic, name: ctl,
             param: [{name: tag, value: $(var x)}]}
- group:
    scoped: false
    children:
    - let: {name: y, value: leaked}
- node: {pkg: gso_controller, exec: homeokinetic, name: ctl2,
         param: [{name: tag, value: "$(var x)-$(var y)"}]}
"""
    inner, outer = resolve(tmp_path, text)
    assert "__ns:=/robot1" in inner["cmd"] and 'tag:=inner' in inner["cmd"]
    assert not any(a.startswith("__ns:=") for a in outer["cmd"])
    assert 'tag:=outer-leaked' in outer["cmd"]
    # a group whose value is the plain list of its children (the Jazzy docs' form; it was
    # refused: "'group' needs attributes"): scoped, as with children:
    listed = text.replace("- group:\n    children:\n", "- group:\n")
    inner, outer = resolve(tmp_path, listed.replace(
        "- group:\n    scoped: false\n    children:\n    - let: {name: y, value: leaked}\n",
        "- let: {name: y, value: leaked}\n"))
    assert "__ns:=/robot1" in inner["cmd"] and 'tag:=inner' in inner["cmd"]
    assert 'tag:=outer-leaked' in outer["cmd"]


def test_param_types_nested_params_ros_args_env_and_output_are_honoured(tmp_path):
    text = """
launch:
- set_env: {name: GSO_TEST_VAR, value: from-set-env}
- node:
    pkg: gso_controller
    exec: homeokinetic
    output: screen
    ros_args: "--log-level debug"
    env: [{name: GSO_OTHER, value: "1"}]
    param:
    - {name: gamma, value: 1.0, type: float}
    - {name: motor_names, value: [a, b], type: list_of_str}
    - {name: group, param: [{name: inner, value: 3}]}
"""
    (node,) = resolve(tmp_path, text)
    cmd = node["cmd"]
    assert "gamma:=1.0" in cmd and 'motor_names:=[a, b]' in cmd and "group.inner:=3" in cmd
    i = cmd.index("--ros-args")  # (ros_args first, as launch_ros: rcl's first rule wins)
    assert cmd[i + 1:i + 3] == ["--log-level", "debug"]
    assert node["env"]["GSO_TEST_VAR"] == "from-set-env" and node["env"]["GSO_OTHER"] == "1"
    assert node["output"] == "screen"


@pytest.mark.parametrize("entity, message", [
    ("- node: {pkg: gso_controller, exec: homeokinetic, emulate_tty: 'true'}",
     "test.launch.yaml:3: emulate_tty must be a bool"),
    ("- node: {pkg: gso_controller, exec: homeokinetic, sigterm_timeout: '2'}",
     "'node' attribute 'sigterm_timeout' must be a float, got str '2'"),
    # (launch takes .inf, and the launch can then be stopped only by SIGKILL, the node
    # orphaned)
    ("- node: {pkg: gso_controller, exec: homeokinetic, sigterm_timeout: .inf}",
     "sigterm_timeout 'inf' is not a finite number of seconds >= 0"),
    ("- let: {name: sigkill_timeout, value: inf}\n"
     "- node: {pkg: gso_controller, exec: homeokinetic}",
     "sigkill_timeout 'inf' is not a finite number of seconds >= 0"),
    ("- node: {pkg: gso_controller, exec: homeokinetic, respawn: true}",
     "'node' attribute 'respawn' must be a string, got bool True (quote it: respawn: 'true')"),
    ("- node: {pkg: gso_controller, exec: homeokinetic, respawn_max_retries: 2.0}",
     "'node' attribute 'respawn_max_retries' must be an int, got float 2.0"),
    ("- set_remap: {from: a, to: b, where: c}",
     "test.launch.yaml:3: 'set_remap' has attribute(s) where"),
    ("- set_parameter: {name: a, value: '[1, 2]'}",
     "launch passes a list to the node as the text '(1, 2)'"),
    ("- set_parameter: {name: a, value: ''}", "is not a parameter value"),
    ("- set_parameter: {name: a, value: 1}", "'set_parameter' attribute 'value' must be a "
     "string, got int 1"),
    ("- timer: {children: []}", "test.launch.yaml:3: 'timer' needs 'period'"),
    ("- timer: {period: soon, children: []}", "timer period 'soon' is not a number"),
    ("- node: {pkg: gso_controller, exec: homeokinetic, output: loud}",
     "test.launch.yaml:3: output 'loud'"),
    ("- executable: {cmd: \"echo $(any true)\"}", "$(any ...) fails in Jazzy"),
    ("- executable: {cmd: \"echo $(var nowhere)\"}", "'nowhere' does not exist"),
    ("- arg: {name: mode, default: fast, choice: [{value: slow}, {value: medium}]}",
     "not one of"),
    # (`choices` is not Jazzy's: its launch_yaml raises on the key)
    ("- arg: {name: mode, default: slow, choices: [slow, medium]}",
     "'arg' has attribute(s) choices"),
    ("- arg: {name: mode, default: slow, choice: [slow]}", "'choice' needs {value: ...}"),
    # text where launch_yaml wants text (it raises TypeError on a number or a bool)
    ("- arg: {name: n, default: 0}", "'arg' attribute 'default' must be a string, got int 0"),
    ("- node: {pkg: gso_controller, exec: homeokinetic, if: true}",
     "'node' attribute 'if' must be a string, got bool True (quote it: if: 'true')"),
])
def test_anything_the_launcher_would_read_differently_is_refused_with_key_and_line(
        tmp_path, entity, message):
    with pytest.raises(CliError, match=message.replace("(", r"\(").replace(")", r"\)")
                       .replace("$", r"\$")):
        resolve(tmp_path, f"# a comment line\nlaunch:\n{entity}\n")


@pytest.mark.parametrize("name", ["scenario", "robot", "show_args_case"])
def test_show_args_prints_what_the_upstream_launch_printed(name):
    """`-s` of our launch files, character for character as the upstream `ros2 launch`
    (Jazzy) printed it (tests/data/launch/<name>.show_args.upstream.txt, recorded with
    it), substitution defaults described as it describes them; show_args_case (a file of
    tests/data/launch): choices in the description, a required argument without a default
    line, arguments under a condition marked '*' with launch's footnote."""
    where = ["gso_experiments", f"{name}.launch.yaml"] if name != "show_args_case" else [
        str(REPO / f"tests/data/launch/{name}.launch.yaml")]
    res = subprocess.run(["ros2", "launch", *where, "-s"],
                         env=ros_env(1), capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    expected = (REPO / f"tests/data/launch/{name}.show_args.upstream.txt").read_text()
    assert res.stdout == expected


def test_log_prints_its_message_as_launch_user_in_order_and_after_its_timer(tmp_path):
    """launch's LogInfo (`log: {message}`; the screen format '[{levelname}] [{name}]:
    {msg}' of launch 3.4.3's logging, logger launch.user); it was refused as unsupported."""
    (tmp_path / "l.launch.yaml").write_text("""
launch:
- arg: {name: who, default: world}
- timer: {period: 0.3, children: [{log: {message: "later $(var who)"}}]}
- log: {message: "hello $(var who)"}
- executable: {cmd: "echo ran", name: e, output: screen}
""")
    res = subprocess.run(["ros2", "launch", str(tmp_path / "l.launch.yaml"), "who:=you"],
                         env={**ros_env(1), "ROS_LOG_DIR": str(tmp_path / "logs")},
                         capture_output=True, text=True, timeout=60)
    lines = [line for line in res.stdout.splitlines() if "launch.user" in line or "ran" in
             line]
    assert res.returncode == 0, res.stdout + res.stderr
    assert lines[0] == "[INFO] [launch.user]: hello you" and lines[-1] == \
        "[INFO] [launch.user]: later you" and "[e-1] ran" in lines, res.stdout
    (tmp_path / "n.launch.yaml").write_text("launch:\n- log: {message: 5}\n")
    res = subprocess.run(["ros2", "launch", str(tmp_path / "n.launch.yaml")], env=ros_env(1),
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 1 and "'log' attribute 'message' must be a string" in res.stderr


def test_substitutions_read_as_the_upstream_launch_read_them(tmp_path):
    """Every case of tests/data/launch/substitution_cases.txt against what the upstream
    `ros2 launch` (Jazzy) did with it (recorded by record_substitutions.py beside it):
    the same argv, or a refusal where it refused ($(optenv) is not a launch substitution,
    two spaces between arguments are not allowed, a quote left open is refused, ...)."""
    data = json.loads((REPO / "tests/data/launch/substitutions.json").read_text())
    sys.path.insert(0, str(REPO / "tests/data/launch"))
    from record_substitutions import launch_file
    assert data["cases"], "no recorded cases"
    wrong = []
    for case in data["cases"]:
        path = tmp_path / "case.launch.yaml"
        path.write_text(launch_file(case["case"]))
        try:
            entities: list = []
            collect(str(path), Scope({}, {**os.environ, "HOME": "/root"}), entities)
            argv = [a.replace(str(tmp_path), "<dir>") for a in entities[0]["cmd"][4:]]
        except CliError as exc:
            argv = None
            assert "\n" not in str(exc) and str(exc).startswith("launch: "), exc
        if argv != case["argv"]:
            wrong.append(f"{case['case']!r}: upstream {case['argv']}, ours {argv}")
    assert not wrong, "\n".join(wrong)


def test_hostile_files_and_values_are_one_line_each(tmp_path):
    """A binary file, a file that includes itself (directly or through another), a mapping
    given where launch wants a parameter value, an alias bomb where it wants text: each is
    one CliError line, at once (the bomb took 1.5 GB and ran on; upstream refuses it too,
    and hangs on the self-include)."""
    cases = []
    (tmp_path / "bin.launch.yaml").write_bytes(b"\x7fELF\x02\x01\x00\xd0\xff" * 30)
    cases.append((tmp_path / "bin.launch.yaml", {}, r"not a text \(YAML\) launch file"))
    (tmp_path / "self.launch.yaml").write_text(
        f"launch:\n- include: {{file: {tmp_path / 'self.launch.yaml'}}}\n")
    cases.append((tmp_path / "self.launch.yaml", {}, "includes itself"))
    (tmp_path / "a.launch.yaml").write_text(
        f"launch:\n- include: {{file: {tmp_path / 'b.launch.yaml'}}}\n")
    (tmp_path / "b.launch.yaml").write_text(
        f"launch:\n- include: {{file: {tmp_path / 'a.launch.yaml'}}}\n")
    cases.append((tmp_path / "a.launch.yaml", {}, "a.launch.yaml -> .*b.launch.yaml -> "))
    (tmp_path / "g.launch.yaml").write_text(
        "launch:\n- arg: {name: gamma, default: '0.1'}\n- node: {pkg: gso_controller, "
        "exec: homeokinetic, param: [{name: gamma, value: $(var gamma)}]}\n")
    cases.append((tmp_path / "g.launch.yaml", {"gamma": "{a: 1}"},
                  "parameter 'gamma': '{a: 1}' read as YAML is a dict"))
    levels = ["a: &a [" + ",".join(['"x"'] * 9) + "]"]
    for prev, name in zip("abcdefg", "bcdefgh", strict=True):
        levels.append(f"{name}: &{name} [" + ",".join([f"*{prev}"] * 9) + "]")
    (tmp_path / "bomb.launch.yaml").write_text(
        "\n".join(levels) + "\nlaunch:\n- arg: {name: b, default: *h}\n")  # 9^8 strings
    cases.append((tmp_path / "bomb.launch.yaml", {}, "'default' must be a string"))
    # the other frontends: said for what they are (they were "not valid YAML", "no 'launch'
    # key")
    (tmp_path / "p.launch.py").write_text("from launch import LaunchDescription\n"
                                          "def generate_launch_description():\n"
                                          "    return LaunchDescription([])\n")
    cases.append((tmp_path / "p.launch.py", {}, "is a Python launch file: .*real `ros2 launch`"))
    (tmp_path / "x.launch.xml").write_text('<launch><node pkg="a" exec="b"/></launch>\n')
    cases.append((tmp_path / "x.launch.xml", {}, r"x.launch.xml:1: package 'a' not found"))
    bomb = ('<?xml version="1.0"?>\n<!DOCTYPE l [<!ENTITY a "aaaaaaaaaa">'
            '<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]>\n<launch><arg name="x" '
            'default="&b;"/></launch>\n')
    (tmp_path / "bomb.launch.xml").write_text(bomb)
    cases.append((tmp_path / "bomb.launch.xml", {}, "bomb.launch.xml:2: a DOCTYPE is not allowed"))
    (tmp_path / "cut.launch.xml").write_text('<launch><node pkg="a" exec=')
    cases.append((tmp_path / "cut.launch.xml", {}, "cut.launch.xml is not valid XML"))
    (tmp_path / "odd.launch.xml").write_text('<launch><node exec="sh"><what/></node></launch>')
    cases.append((tmp_path / "odd.launch.xml", {}, r"odd.launch.xml:1: <what> inside <node>"))
    (tmp_path / "root.launch.xml").write_text('<robot/>')
    cases.append((tmp_path / "root.launch.xml", {}, "the root element is <robot>"))
    # nested thousands deep (read recursively: a RecursionError traceback)
    (tmp_path / "deep.launch.xml").write_text("<launch>" + "<group>" * 5000 +
                                              "</group>" * 5000 + "</launch>")
    cases.append((tmp_path / "deep.launch.xml", {}, "elements nested more than 100 deep"))
    (tmp_path / "deep.launch.yaml").write_text("launch:\n" + "".join(
        "  " * i + "- group:\n" for i in range(1, 3000)))
    cases.append((tmp_path / "deep.launch.yaml", {}, "nested too deep"))
    for path, cli, message in cases:
        t0 = time.monotonic()
        with pytest.raises(CliError, match=message) as err:
            collect(str(path), Scope(dict(cli), dict(os.environ)), [])
        assert "\n" not in str(err.value) and time.monotonic() - t0 < 5, (path, err.value)


def test_a_launch_log_folder_that_cannot_be_made_is_one_line(tmp_path, monkeypatch):
    """(ROS_LOG_DIR under a file: a FileExistsError / NotADirectoryError traceback.)"""
    from gso_ros2cli.launch import LaunchLog, log_folder
    (tmp_path / "afile").write_text("")
    monkeypatch.setenv("ROS_LOG_DIR", str(tmp_path / "afile" / "logs"))
    with pytest.raises(CliError, match="cannot make the launch log folder .*afile/logs/") \
            as err:
        LaunchLog(log_folder())
    assert "\n" not in str(err.value)


def test_a_node_without_pkg_runs_a_path_or_a_program_on_path(tmp_path):
    """(`node` without `pkg`, as launch_ros' own tests write it: a KeyError traceback.)"""
    script = tmp_path / "talker.sh"
    script.write_text("#!/bin/sh\necho hi\n")
    script.chmod(0o755)
    node, = resolve(tmp_path, f"launch:\n- node: {{exec: {script}, name: t}}\n")
    assert node["cmd"][0] == str(script) and "__node:=t" in node["cmd"]
    assert node["name"] == "talker.sh"  # (the output's label: the executable, as launch)
    node, = resolve(tmp_path, "launch:\n- node: {exec: sh}\n")
    assert os.path.basename(node["cmd"][0]) == "sh" and node["name"] == "sh"
    with pytest.raises(CliError, match="test.launch.yaml:2: executable 'no_such_program_x'"):
        resolve(tmp_path, "launch:\n- node: {exec: no_such_program_x}\n")
    with pytest.raises(CliError, match="'node' needs 'exec'"):
        resolve(tmp_path, "launch:\n- node: {pkg: gso_controller}\n")


def test_nodes_get_what_the_upstream_launch_gave_them(tmp_path):
    """Every case of tests/data/launch/node_cases.yaml against what a node got from the
    upstream `ros2 launch` (Jazzy; recorded by record_launch.py): argv, name, namespace,
    each parameter with its type, remaps - or a refusal where upstream refused the file.
    Ours is resolved here and its command run as the launcher runs it."""
    import yaml
    data = json.loads((REPO / "tests/data/launch/node_cases.json").read_text())
    cases = yaml.safe_load((REPO / "tests/data/launch/node_cases.yaml").read_text())
    assert [c["case"] for c in cases] == [c["case"] for c in data["cases"]], "re-record"
    report = str(REPO / "tests/data/launch/report_node.py")
    from rosproc import fresh_domain
    env = ros_env(fresh_domain())
    commands = []  # per case: the node's command, or None (refused)
    for i, case in enumerate(cases):
        (tmp_path / str(i)).mkdir()
        path = tmp_path / str(i) / ("case.launch.xml" if "xml" in case else "case.launch.yaml")
        path.write_text(case.get("launch", case.get("xml")).replace("REPORT", report).replace(
            "PARAMS_FILE", str(REPO / "tests/data/launch/allow_substs.params.yaml")))
        cli = dict(a.split(":=", 1) for a in case.get("args", []))
        try:
            entities: list = []
            collect(str(path), Scope(cli, dict(os.environ)), entities)
        except CliError as exc:
            assert "\n" not in str(exc) and str(exc).startswith("launch: "), exc
            commands.append(None)
        else:
            commands.append(entities[0]["cmd"])

    def got_of(cmd):
        if cmd is None:
            return None
        res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60)
        lines = [x for x in res.stdout.splitlines() if x.startswith("REPORT ")]
        return json.loads(lines[0][7:]) if lines else {"failed": res.stderr[-300:]}
    with ThreadPoolExecutor(3) as pool:  # (each node starts rclpy: three at a time)
        gots = list(pool.map(got_of, commands))
    wrong = []
    for case, recorded, got in zip(cases, data["cases"], gots, strict=True):
        if got != recorded["got"]:
            wrong.append(f"{case['case']}:\n  upstream {recorded['got']}\n  ours     {got}")
    assert not wrong, "\n".join(wrong)


def test_the_launcher_prints_and_logs_what_the_upstream_launch_did(tmp_path):
    """Every case of tests/data/launch/output_cases.yaml (group scoped / forwarding / keep,
    timer, exec_name, process labels, the died line, what each `output` sends where) run by
    our `ros2 launch`: the same process lines on the screen and in the launch log file
    (each after its time, the launcher's own lines too) as the upstream wrote
    (record_launch.py); where it refused the file, ours refuses it too, and its log says
    why in one [ERROR] line."""
    import shutil

    import yaml
    sys.path.insert(0, str(REPO / "tests/data/launch"))
    from record_launch import launch, outputs
    from rosproc import fresh_domain
    data = json.loads((REPO / "tests/data/launch/output_cases.json").read_text())
    cases = yaml.safe_load((REPO / "tests/data/launch/output_cases.yaml").read_text())
    assert [c["case"] for c in cases] == [c["case"] for c in data["cases"]], "re-record"
    env = ros_env(fresh_domain())
    ros2 = shutil.which("ros2", path=env["PATH"])
    wrong = []
    # (most cases wait - timers, Ctrl-C escalations, respawn delays -: two at a time, the
    # interrupted ones, the longest, first; their processes must be up within 1.5 s, so
    # not more beside them)
    with ThreadPoolExecutor(2) as pool:
        started = {i: pool.submit(launch, ros2, cases[i], env)
                   for i in sorted(range(len(cases)), key=lambda i: "interrupt" not in cases[i])}
        results = [started[i].result() for i in range(len(cases))]
    for case, recorded, res in zip(cases, data["cases"], results, strict=True):
        got, want = outputs(res), recorded["got"]
        if want["screen"] is None:  # refused (before the launch: nothing in any log)
            assert res.returncode != 0 and res.stderr, case["case"]
        if any("Caught exception" in x for x in want["log"]):  # refused (reasons worded apart)
            assert res.returncode != 0 and res.stdout + res.stderr, case["case"]
            errors = [x for x in got["log"] if x.startswith("[ERROR] [launch]: ")]
            if len(errors) != 1:
                wrong.append(f"{case['case']}: not one error line in the log: {got['log']}")
            got = {**got, "log": [x for x in got["log"] if not x.startswith("[ERROR]")]}
            want = {**want, "log": [x for x in want["log"]
                                    if not x.startswith(("[ERROR]", "NO TIME"))]}
        if got != want:
            wrong.append(f"{case['case']}:\n  upstream {want}\n  ours     {got}"
                         f"\n  {res.stderr[-300:]}")
    assert not wrong, "\n".join(wrong)



def test_a_screen_closed_early_leaves_the_launch_running_and_logging(tmp_path):
    """`ros2 launch ... | head -3`: the reader of the screen goes; the processes run to
    their end and the launch log gets every line of the launcher (the launcher died of a
    BrokenPipeError, taking its processes with it)."""
    launch = tmp_path / "p.launch.yaml"
    launch.write_text("launch:\n"
                      "- executable: {cmd: \"seq 1 20000\", name: talk, output: screen}\n"
                      "- executable: {cmd: \"sleep 1.5\", name: s}\n")
    proc = subprocess.Popen(["ros2", "launch", str(launch)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE,
                            env={**ros_env(1), "ROS_LOG_DIR": str(tmp_path / "logs")})
    try:
        first = [proc.stdout.readline() for _ in range(3)]  # (as head -3 reads)
        assert first[0].startswith(b"[INFO] [launch]: All log files"), first
        proc.stdout.close()
        err = proc.stderr.read().decode()
        assert proc.wait(timeout=60) == 0, err
        assert "Traceback" not in err, err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    log = next((tmp_path / "logs").glob("*/launch.log")).read_text()
    for label in ("talk-1", "s-2"):
        assert f"[INFO] [{label}]: process has finished cleanly" in log, log


def test_print_shows_what_would_run_and_debug_says_each_command(tmp_path):
    """`ros2 launch -p` prints each process the file resolves to (its command line) and
    starts none; `-d` runs it at DEBUG verbosity with each process's command line,
    environment changes and working folder before it starts (both were refused)."""
    launch = tmp_path / "d.launch.yaml"
    launch.write_text("launch:\n- arg: {name: word, default: hi}\n"
                      "- set_env: {name: GSO_DEBUG_VAR, value: 'on'}\n"
                      "- executable: {cmd: \"echo $(var word)\", name: say, output: screen}\n")
    env = {**ros_env(1), "ROS_LOG_DIR": str(tmp_path / "logs")}
    res = subprocess.run(["ros2", "launch", "-p", str(launch), "word:=there"], env=env,
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert res.stdout.splitlines()[1:] == [
        "└── ExecuteProcess(name='say', cmd=['echo', 'there'], cwd=None, output='screen')"], \
        res.stdout
    assert not (tmp_path / "logs").exists()  # (nothing launched)
    res = subprocess.run(["ros2", "launch", "-d", str(launch)], env=env, capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    lines = res.stdout.splitlines()
    assert "[INFO] [launch]: Default logging verbosity is set to DEBUG" in lines, lines
    debug = [x for x in lines if x.startswith("[DEBUG] [say-1]: ")]
    assert debug == ["[DEBUG] [say-1]: cmd ['echo', 'hi'], cwd None, env set "
                     "{'GSO_DEBUG_VAR': 'on'}, env unset []"], lines
    assert "[say-1] hi" in lines


@pytest.mark.parametrize("gamma", [
    "x' + str(__import__('os').system('touch PWN')) + '", "0.1'", '"; touch PWN; "'])
def test_the_scenario_file_never_runs_a_launch_argument_as_code(tmp_path, gamma):
    """scenario.launch.yaml compares gamma as text ($(equals)); it evaluated it as Python
    ($(eval "'$(var gamma)' != ''")), so a gamma could run code, even under -p."""
    env = {**ros_env(1), "ROS_LOG_DIR": str(tmp_path / "logs")}
    res = subprocess.run(["ros2", "launch", "-p", "gso_experiments", "scenario.launch.yaml",
                          f"gamma:={gamma}"], env=env, cwd=tmp_path, capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert not (tmp_path / "PWN").exists()
    controller = [x for x in res.stdout.splitlines() if "homeokinetic" in x]
    assert len(controller) == 1 and "gamma:=" in controller[0], res.stdout


def test_equals_compares_as_launch_does(tmp_path):
    """$(equals a b) / $(not-equals a b): truth values as truth values, numbers as floats
    (math.isclose), the rest as text (launch 3.4's EqualsSubstitution)."""
    cases = [("true", "1", True), ("False", "0", True), ("1.0", "1", True),
             ("1e-3", "0.001", True), ("abc", "abc", True), ("abc", "ABC", False),
             ("gamma=", "gamma=", True), ("gamma=0.1", "gamma=", False), ("nan", "nan", False)]
    lines = "".join(f"- executable: {{cmd: 'echo $(equals {a} {b}) $(not-equals {a} {b})', "
                    f"name: c{k}}}\n" for k, (a, b, _) in enumerate(cases))
    ents = resolve(tmp_path, "launch:\n" + lines)
    got = [e["cmd"][1:] for e in ents]
    assert got == [[str(same).lower(), str(not same).lower()] for _, _, same in cases]


def test_launch_arguments_are_read_by_ros2launchs_rule(tmp_path):
    """`name:=` alone is malformed (ros2launch refuses it; it was taken as an empty
    value); `a:=b:=` gives a the value 'b:='."""
    launch = tmp_path / "a.launch.yaml"
    launch.write_text("launch:\n- arg: {name: a, default: x}\n"
                      "- executable: {cmd: \"echo $(var a)\", name: say}\n")
    env = {**ros_env(1), "ROS_LOG_DIR": str(tmp_path / "logs")}
    for bad in ("a:=", ":=b", "a"):
        res = subprocess.run(["ros2", "launch", "-p", str(launch), bad], env=env,
                             capture_output=True, text=True, timeout=60)
        assert res.returncode == 1 and f"malformed launch argument '{bad}'" in res.stderr, \
            (bad, res.stdout, res.stderr)
    (node,) = resolve(tmp_path, launch.read_text(), a="b:=")
    assert node["cmd"] == ["echo", "b:="]


def test_a_group_that_does_not_forward_starts_from_the_launchs_own_environment(tmp_path):
    """(launch's GroupAction, forwarding false: the launch configurations reset - the
    pushed ROS namespace with them - and the environment back to the launch's own; ours
    kept both.) ros_args come first, so their `__node` wins over `name`."""
    text = """
launch:
- set_env: {name: GSO_OUTER, value: outer}
- push-ros-namespace: {namespace: robot1}
- group:
    scoped: true
    forwarding: false
    keep: [{name: who, value: kept}]
    children:
    - node: {pkg: gso_controller, exec: homeokinetic, name: inside,
             param: [{name: tag, value: "$(var who)"}]}
- node: {pkg: gso_controller, exec: homeokinetic, name: outside, ros_args: "-r __node:=mine"}
"""
    inside, outside = resolve(tmp_path, text)
    assert "GSO_OUTER" not in inside["env"] and outside["env"]["GSO_OUTER"] == "outer"
    assert not any(a.startswith("__ns:=") for a in inside["cmd"]), inside["cmd"]
    assert "tag:=kept" in inside["cmd"] and "__ns:=/robot1" in outside["cmd"]
    rules = [a for a in outside["cmd"] if a.startswith("__node:=")]
    assert rules == ["__node:=mine", "__node:=outside"], outside["cmd"]


def test_a_params_file_with_allow_substs_is_substituted_before_the_node_reads_it(tmp_path):
    """(launch_ros' ParameterFile(allow_substs=True): $(var ...) and $(env ...) inside the
    file are substituted - 42 reaches the node as an integer; ours passed the literal.)"""
    params = tmp_path / "p.yaml"
    params.write_text("/**:\n  ros__parameters:\n    answer: $(var answer)\n"
                      "    home: $(env GSO_TEST_HOME nowhere)\n")
    text = f"""
launch:
- arg: {{name: answer, default: "42"}}
- node: {{pkg: gso_controller, exec: homeokinetic, name: a,
          param: [{{from: "{params}", allow_substs: true}}]}}
- node: {{pkg: gso_controller, exec: homeokinetic, name: b, param: [{{from: "{params}"}}]}}
"""
    a, b = resolve(tmp_path, text)
    given = a["cmd"][a["cmd"].index("--params-file") + 1]
    assert given != str(params)
    assert open(given).read() == ("/**:\n  ros__parameters:\n    answer: 42\n"
                                  "    home: nowhere\n")
    assert b["cmd"][b["cmd"].index("--params-file") + 1] == str(params)
    os.unlink(given)


def test_var_with_a_default_if_find_exec_and_file_content_substitute_as_launch_does(tmp_path):
    """launch 3.4's `$(var name default)`, `$(if cond then else)`, `$(find-exec name)` and
    `$(file-content path)` (each was refused as unsupported)."""
    import shutil
    content = tmp_path / "word.txt"
    content.write_text("hello")
    cmd = ("echo $(var missing fallback) $(if $(var enabled) yes no) x$(if false a) "
           f"[$(file-content {content})] $(find-exec sh)")
    text = f"launch:\n- arg: {{name: enabled, default: 'true'}}\n" \
        f"- executable: {{cmd: \"{cmd}\", name: e}}\n"
    (e,) = resolve(tmp_path, text)
    assert e["cmd"][1:] == ["fallback", "yes", "x", "[hello]", shutil.which("sh")], e["cmd"]
    for bad, says in (("$(if maybe a b)", "condition value 'maybe'"),
                      ("$(find-exec no_such_program_zz)", "not found on the PATH"),
                      (f"$(file-content {tmp_path / 'none'})", "File not found")):
        with pytest.raises(CliError, match=says.replace("(", r"\(").replace(")", r"\)")):
            resolve(tmp_path, f"launch:\n- executable: {{cmd: \"echo {bad}\", name: e}}\n")


def test_anon_exec_in_pkg_and_the_launch_log_dir_substitute_as_launch_does(tmp_path):
    """(All three were refused.) `$(anon NAME)`: one name per NAME for the whole launch,
    NAME_host_pid_number with '.', '-', ':' made '_', another for another NAME;
    `$(exec-in-pkg EXEC PKG)`: the executable in the package's lib folder;
    `$(launch_log_dir)` / `$(log_dir)`: the launch's log folder."""
    import socket
    text = ("launch:\n- executable: {cmd: \"echo $(anon n.a) $(anon n.a) $(anon b) "
            "$(exec-in-pkg homeokinetic gso_controller)\", name: e}\n"
            "- executable: {cmd: \"echo $(launch_log_dir) $(log_dir)\", name: f}\n")
    path = tmp_path / "test.launch.yaml"
    path.write_text(text)
    entities: list = []
    collect(str(path), Scope({}, dict(os.environ), log_dir="/logs/here"), entities)
    first, again, other, exe = entities[0]["cmd"][1:]
    host = socket.gethostname().replace(".", "_").replace("-", "_").replace(":", "_")
    assert first == again and first != other, (first, other)
    assert first.startswith(f"n_a_{host}_{os.getpid()}_") and first.split("_")[-1].isdigit()
    assert other.startswith(f"b_{host}_{os.getpid()}_")
    assert exe.endswith("/lib/gso_controller/homeokinetic") and os.access(exe, os.X_OK)
    assert entities[1]["cmd"][1:] == ["/logs/here", "/logs/here"]
    for bad, says in (("$(exec-in-pkg no_such_exe gso_controller)", "executable 'no_such_exe'"),
                      ("$(exec-in-pkg x no_such_package_q)", "package 'no_such_package_q'"),
                      ("$(anon)", "takes 1 argument"), ("$(log_dir)", "no log folder")):
        with pytest.raises(CliError, match=re.escape(says)):
            resolve(tmp_path, f"launch:\n- executable: {{cmd: \"echo {bad}\", name: e}}\n")


def test_shutdown_ros_timer_set_ros_log_dir_and_set_use_sim_time_act_as_launch_ros(tmp_path):
    """(All were refused.) A `shutdown` in a timer ends the launch then, its processes
    stopped as by Ctrl-C, exit 0; `ros_timer` delays as a timer (wall time);
    `set_ros_log_dir` joins its folder to ROS_LOG_DIR (an absolute one replaces it), for
    what comes after it; `set_use_sim_time` fails, as in Jazzy's launch_ros whatever the
    value (tests/data/launch/output_cases.yaml records it)."""
    text = f"""
launch:
- set_env: {{name: ROS_LOG_DIR, value: {tmp_path}/logs}}
- executable: {{cmd: "echo before", name: a}}
- set_ros_log_dir: {{new_log_dir: sub}}
- ros_timer: {{period: 1.5, children: [{{executable: {{cmd: "echo later", name: b}}}}]}}
- set_ros_log_dir: {{new_log_dir: /abs/where}}
- executable: {{cmd: "echo after", name: c}}
"""
    a, b, c = resolve(tmp_path, text)
    assert a["env"]["ROS_LOG_DIR"] == f"{tmp_path}/logs" and a["delay"] == 0.0
    assert b["env"]["ROS_LOG_DIR"] == f"{tmp_path}/logs/sub" and b["delay"] == 1.5
    assert c["env"]["ROS_LOG_DIR"] == "/abs/where"
    for bad, says in (("- set_use_sim_time: {value: 'false'}", "fails in Jazzy's launch_ros"),
                      ("- set_use_sim_time: {value: 'true'}", "whatever its value")):
        with pytest.raises(CliError, match=re.escape(says)):
            resolve(tmp_path, f"launch:\n{bad}\n")
    path = tmp_path / "stop.launch.yaml"
    path.write_text("launch:\n- executable: {cmd: \"sleep 30\", name: s}\n"
                    "- timer: {period: 1.0, children: [{shutdown: {reason: done}}]}\n")
    res = subprocess.run(["ros2", "launch", str(path)], capture_output=True, text=True,
                         timeout=60, env={**ros_env(1), "ROS_LOG_DIR": str(tmp_path / "l")})
    assert res.returncode == 0, res.stdout + res.stderr
    # (stopped, not ended by itself after its 30 s)
    assert "sending signal 'SIGINT' to process[s-1]" in res.stdout + res.stderr
    assert "Traceback" not in res.stderr


def test_append_env_reset_env_and_set_parameters_from_file_act_as_launch_does(tmp_path):
    """(All three were refused.) append_env adds with the path separator (or prepends, or
    another separator); reset_env brings back the launch's own environment;
    set_parameters_from_file gives every later node in scope the file, before its own."""
    text = f"""
launch:
- set_env: {{name: GSO_P, value: a}}
- append_env: {{name: GSO_P, value: b}}
- append_env: {{name: GSO_P, value: z, prepend: true, separator: ';'}}
- append_env: {{name: GSO_NEW, value: only}}
- executable: {{cmd: "echo one", name: one}}
- reset_env:
- set_parameters_from_file: {{filename: {tmp_path / 'p.yaml'}}}
- node: {{pkg: gso_controller, exec: homeokinetic, name: two, param: [{{name: gamma, value: 0.1}}]}}
"""
    one, two = resolve(tmp_path, text)
    assert one["env"]["GSO_P"] == f"z;a{os.pathsep}b" and one["env"]["GSO_NEW"] == "only"
    assert "GSO_P" not in two["env"] and "GSO_NEW" not in two["env"]
    cmd = two["cmd"]
    assert cmd.index("--params-file") < cmd.index("gamma:=0.1")
    assert cmd[cmd.index("--params-file") + 1] == str(tmp_path / "p.yaml")


def test_command_substitutes_its_output_and_fails_or_warns_on_stderr_as_launch(tmp_path):
    """launch's $(command CMD [on_stderr]) (it was refused): the command's stdout; a
    non-zero exit or (by default) any stderr ends the launch with one line; warn: the
    output with a warning; capture: stderr in the output."""
    ok = "launch:\n- executable: {cmd: \"echo [$(command 'printf hi')]\", name: e}\n"
    (e,) = resolve(tmp_path, ok)
    assert e["cmd"] == ["echo", "[hi]"]
    noisy = "sh -c 'printf out; printf oops >&2'"
    for mode, expect in (("warn", "[out]"), ("ignore", "[out]"), ("capture", "[outoops]")):
        sub = f'$(command \\"{noisy}\\" {mode})'
        text = f"launch:\n- executable: {{cmd: \"echo [{sub}]\", name: e}}\n"
        (e,) = resolve(tmp_path, text)
        assert e["cmd"] == ["echo", expect], (mode, e["cmd"])
    for bad, says in ((f"$(command \\\"{noisy}\\\")", "showed stderr output"),
                      ("$(command false)", "executed command failed. Command: false"),
                      ("$(command no_such_program_zz)", "file not found"),
                      ("$(command true loud)", "expected 'on_stderr'")):
        with pytest.raises(CliError, match=says):
            resolve(tmp_path, f"launch:\n- executable: {{cmd: \"echo {bad}\", name: e}}\n")
