# Launch files whose processes' output both launchers must print alike (groups, keep,
# scoped text, timer, exec_name, process labels, the died line). Recorded from the upstream
# `ros2 launch` by record_launch.py into output_cases.json; REPORT is report_node.py.
- case: scoped given as the text 'false' is true
  launch: |
    launch:
    - arg: {name: x, default: outer}
    - group:
        scoped: 'false'
        children:
        - let: {name: y, value: leaked}
    - executable: {cmd: "echo A $(var x)", output: screen}
- case: scoped given as the text 'false' keeps its let inside
  launch: |
    launch:
    - group:
        scoped: 'false'
        children:
        - let: {name: y, value: leaked}
    - executable: {cmd: "echo E $(var y)", output: screen}
- case: scoped false (a YAML bool) lets its let out
  launch: |
    launch:
    - group:
        scoped: false
        children:
        - let: {name: y, value: leaked}
    - executable: {cmd: "echo F $(var y)", output: screen}
- case: forwarding false with keep
  launch: |
    launch:
    - arg: {name: x, default: outer}
    - let: {name: z, value: zz}
    - group:
        forwarding: false
        keep: [{name: x, value: "$(var x)"}, {name: w, value: "$(var z)-w"}]
        children:
        - executable: {cmd: "echo B $(var x) $(var w)", output: screen}
    - executable: {cmd: "echo B2 $(var z)", output: screen}
- case: forwarding false hides what keep does not name
  launch: |
    launch:
    - let: {name: z, value: zz}
    - group:
        forwarding: false
        keep: [{name: w, value: "$(var z)-w"}]
        children:
        - executable: {cmd: "echo B $(var z)", output: screen}
- case: keep with forwarding adds to what is forwarded
  launch: |
    launch:
    - let: {name: z, value: zz}
    - group:
        keep: [{name: w, value: "w"}]
        children:
        - executable: {cmd: "echo B3 $(var z) $(var w)", output: screen}
- case: keep without a value
  launch: |
    launch:
    - group:
        keep: [{name: w}]
        children:
        - executable: {cmd: "echo K", output: screen}
- case: exec_name labels a node's output, a timer starts later
  launch: |
    launch:
    - node: {exec: REPORT, exec_name: nodelabel, output: screen}
    - timer:
        period: 1.5
        children:
        - executable: {cmd: "echo T", output: screen}
- case: a timer's period from a substitution
  launch: |
    launch:
    - timer:
        period: '$(eval 0.5)'
        children:
        - executable: {cmd: "echo T2", output: screen}
- case: exec_name on an executable
  launch: |
    launch:
    - executable: {cmd: "echo D", exec_name: mylabel, output: screen}
- case: labels are the executable not the node name, and a death says its cmd
  launch: |
    launch:
    - node: {exec: REPORT, name: renamed, output: screen}
    - executable: {cmd: "sh -c 'exit 3'", name: named_exe, output: screen}
    - executable: {cmd: "sh -c 'echo x; exit 4'", output: screen}
- case: "xml: scoped false lets its let out, forwarding false with keep, timer"
  xml: |
    <launch>
      <let name="z" value="zz"/>
      <group scoped="false">
        <let name="y" value="leaked"/>
      </group>
      <group forwarding="false">
        <keep name="w" value="$(var z)-w"/>
        <executable cmd="echo X1 $(var w)" output="screen"/>
      </group>
      <timer period="0.5">
        <executable cmd="echo X2 $(var y)" output="screen"/>
      </timer>
    </launch>
- case: "xml: an arg with choices"
  xml: |
    <launch>
      <arg name="mode" default="slow">
        <choice value="slow"/>
        <choice value="fast"/>
      </arg>
      <executable cmd="echo X3 $(var mode)" output="screen"/>
    </launch>
- case: "xml: an arg outside its choices"
  xml: |
    <launch>
      <arg name="mode" default="medium">
        <choice value="slow"/>
        <choice value="fast"/>
      </arg>
      <executable cmd="echo X4 $(var mode)" output="screen"/>
    </launch>
- case: "what each output sends to the launch log (log, screen, both, the launcher's lines)"
  launch: |
    launch:
    - log: {message: "hello from the file"}
    - executable: {cmd: "sh -c 'echo S-out; echo S-err >&2; sleep 0.3; echo S-out2'", name: talk, output: screen}
    - executable: {cmd: "sh -c 'echo L-out; echo L-err >&2'", name: quiet, output: log}
    - executable: {cmd: "sh -c 'echo B-out; echo B-err >&2'", name: both, output: both}
    - executable: {cmd: "sh -c 'echo D-out; exit 3'", name: bad}
- case: "Ctrl-C: SIGINT to every process, newest first"
  interrupt: 2.0
  launch: |
    launch:
    - executable: {cmd: "sleep 30", name: sl, output: screen}
    - executable: {cmd: "python3 -c 'import time\nwhile True: time.sleep(1)'", name: py, output: both}
- case: "Ctrl-C: a process that ignores SIGINT and SIGTERM (5 s, SIGTERM, 5 s, SIGKILL)"
  interrupt: 2.0
  launch: |
    launch:
    - executable: {cmd: "python3 -c 'import signal, time\nsignal.signal(2, signal.SIG_IGN)\nsignal.signal(15, signal.SIG_IGN)\nprint(\"stubborn\", flush=True)\nwhile True: time.sleep(1)'", name: stub, output: screen}
- case: "launch-prefix in the file (executable, node)"
  launch: |
    launch:
    - executable: {cmd: "echo P1", name: named, output: screen, launch-prefix: "echo PRE"}
    - executable: {cmd: "echo P2", output: screen, launch-prefix: "echo PRE"}
    - node: {exec: REPORT, name: n1, output: screen, launch-prefix: "echo PRE"}
- case: "--launch-prefix: every process without its own"
  args: [--launch-prefix, "echo PRE -x"]
  launch: |
    launch:
    - executable: {cmd: "echo P3", name: named, output: screen}
    - executable: {cmd: "echo P4", output: screen}
    - executable: {cmd: "echo P5", output: screen, launch-prefix: "echo OWN"}
    - node: {exec: REPORT, name: n1, output: screen}
- case: "--launch-prefix-filter matches the executable's name from its start"
  args: [--launch-prefix, "echo PRE", --launch-prefix-filter, "rep.*"]
  launch: |
    launch:
    - executable: {cmd: "echo P6", output: screen}
    - node: {exec: REPORT, name: n1, output: screen}
- case: "--launch-prefix-filter without --launch-prefix"
  args: [--launch-prefix-filter, "rep.*"]
  launch: |
    launch:
    - executable: {cmd: "echo P7", output: screen}
- case: "launch-prefix as a launch argument"
  args: ["launch-prefix:=echo ARG"]
  launch: |
    launch:
    - executable: {cmd: "echo P8", output: screen}
- case: "-a: every process's output on the screen"
  args: [-a]
  launch: |
    launch:
    - executable: {cmd: "echo P9", name: quiet}
    - executable: {cmd: "echo P10", name: loud, output: screen}
- case: "OVERRIDE_LAUNCH_PROCESS_OUTPUT"
  env: {OVERRIDE_LAUNCH_PROCESS_OUTPUT: screen}
  launch: |
    launch:
    - executable: {cmd: "echo P11", name: quiet}
    - executable: {cmd: "echo P12", name: both, output: both}
- case: "-n"
  args: [-n]
  launch: |
    launch:
    - executable: {cmd: "echo P13", output: screen}
- case: "xml: launch-prefix"
  xml: |
    <launch>
      <executable cmd="echo X5" output="screen" launch-prefix="echo PRE"/>
      <node exec="REPORT" name="n1" output="screen" launch-prefix="echo PRE"/>
    </launch>
- case: "an executable that is not there, a folder: the rest runs"
  launch: |
    launch:
    - executable: {cmd: "nosuchprog x", name: missing}
    - executable: {cmd: "/", name: plain}
    - executable: {cmd: "echo P14", output: screen}
- case: "a prefix that is not there"
  args: [--launch-prefix, nosuchprog]
  launch: |
    launch:
    - executable: {cmd: "echo P15", output: screen}
- case: "a working directory that is not there"
  launch: |
    launch:
    - executable: {cmd: "echo P16", cwd: /nonexistent/dir, output: screen}
    - executable: {cmd: "echo P17", output: screen}
- case: "a node whose executable its package lacks"
  launch: |
    launch:
    - node: {pkg: gso_controller, exec: nosuch_exec, name: n}
    - executable: {cmd: "echo P18", output: screen}
- case: "respawn with a delay and a bound, beside a process that runs on"
  launch: |
    launch:
    - arg: {name: again, default: "true"}
    - executable: {cmd: "sh -c 'echo R; exit 3'", name: r, output: screen, respawn: "$(var again)", respawn_delay: 0.2, respawn_max_retries: 2}
    - executable: {cmd: "sleep 2", name: long}
- case: "respawn of a node that ends cleanly, once"
  launch: |
    launch:
    - node: {exec: REPORT, name: n1, output: screen, respawn: "1", respawn_max_retries: 1}
- case: "respawn false"
  launch: |
    launch:
    - executable: {cmd: "echo F", output: screen, respawn: "false"}
- case: "on_exit shutdown ends the others"
  launch: |
    launch:
    - executable: {cmd: "sh -c 'echo A; sleep 0.5'", name: a, output: screen, on_exit: shutdown}
    - executable: {cmd: "sleep 10", name: long}
- case: "xml: respawn and on_exit"
  xml: |
    <launch>
      <executable cmd="sh -c 'echo X; exit 1'" name="x" output="screen" respawn="true" respawn_delay="0.1" respawn_max_retries="1"/>
      <executable cmd="sh -c 'sleep 1'" name="y" on_exit="shutdown"/>
      <executable cmd="sleep 10" name="z"/>
    </launch>
- case: "respawn a YAML bool"
  launch: |
    launch:
    - executable: {cmd: "echo 1", respawn: true}
- case: "respawn_delay an int"
  launch: |
    launch:
    - executable: {cmd: "echo 1", respawn: "true", respawn_delay: 1}
- case: "respawn_delay negative"
  launch: |
    launch:
    - executable: {cmd: "echo 1", respawn: "true", respawn_delay: -1.0}
- case: "respawn not a bool"
  launch: |
    launch:
    - executable: {cmd: "echo 1", respawn: "maybe"}
- case: "on_exit restart"
  launch: |
    launch:
    - executable: {cmd: "echo 1", on_exit: restart}
- case: "sigterm_timeout: a process that ignores SIGINT gets SIGTERM sooner, the others as before"
  interrupt: 1.5
  launch: |
    launch:
    - executable: {cmd: "python3 -c 'import signal, time\nsignal.signal(2, signal.SIG_IGN)\nprint(\"deaf\", flush=True)\nwhile True: time.sleep(1)'", name: deaf, output: screen, sigterm_timeout: 1.0}
    - executable: {cmd: "sleep 30", name: sl}
- case: "sigterm_timeout and sigkill_timeout as launch arguments"
  interrupt: 1.5
  args: ["sigterm_timeout:=1", "sigkill_timeout:=0.5"]
  launch: |
    launch:
    - executable: {cmd: "python3 -c 'import signal, time\nsignal.signal(2, signal.SIG_IGN)\nsignal.signal(15, signal.SIG_IGN)\nprint(\"stubborn\", flush=True)\nwhile True: time.sleep(1)'", name: stub, output: screen}
- case: "sigkill_timeout an int"
  launch: |
    launch:
    - executable: {cmd: "echo 1", sigkill_timeout: 1}
- case: "xml: sigterm_timeout and sigkill_timeout"
  interrupt: 1.5
  xml: |
    <launch>
      <executable cmd="python3 -c 'import signal, time&#10;signal.signal(2, signal.SIG_IGN)&#10;signal.signal(15, signal.SIG_IGN)&#10;print(&quot;x&quot;, flush=True)&#10;while True: time.sleep(1)'" name="x" output="screen" sigterm_timeout="0.5" sigkill_timeout="0.5"/>
    </launch>
- case: "a shutdown in a timer ends the launch, its processes stopped as by Ctrl-C"
  launch: |
    launch:
    - executable: {cmd: "sleep 20", name: s}
    - timer: {period: 1.0, children: [{shutdown: {reason: done}}]}
- case: "xml: a shutdown without a reason, in a timer"
  xml: |
    <launch>
      <executable cmd="sleep 20" name="s"/>
      <timer period="1.0"><shutdown/></timer>
    </launch>
- case: "ros_timer starts its children later, as a timer"
  launch: |
    launch:
    - ros_timer: {period: 0.5, children: [{executable: {cmd: "echo later", name: l, output: screen}}]}
    - executable: {cmd: "echo now", name: n, output: screen}
- case: "set_ros_log_dir joins a relative folder, replaces with an absolute one"
  launch: |
    launch:
    - set_env: {name: ROS_LOG_DIR, value: /tmp/gso_case_logs}
    - set_ros_log_dir: {new_log_dir: sub}
    - executable: {cmd: "sh -c 'echo A=$ROS_LOG_DIR'", name: a, output: screen}
    - set_ros_log_dir: {new_log_dir: /tmp/gso_case_abs}
    - executable: {cmd: "sh -c 'echo B=$ROS_LOG_DIR'", name: b, output: screen}
- case: "set_use_sim_time false fails"
  launch: |
    launch:
    - set_use_sim_time: {value: 'false'}
    - executable: {cmd: "echo never", name: e, output: screen}
- case: "anon: one name per argument"
  launch: |
    launch:
    - executable: {cmd: "echo $(eval \"'$(anon a)' == '$(anon a)'\") $(eval \"'$(anon a)' == '$(anon b)'\") $(eval \"'$(anon a)'.startswith('a_')\")", name: e, output: screen}
- case: "launch_log_dir and log_dir name the same folder"
  launch: |
    launch:
    - executable: {cmd: "echo $(eval \"'$(launch_log_dir)' == '$(log_dir)'\")", name: e, output: screen}
- case: "exec-in-pkg finds the executable in the package's lib folder"
  launch: |
    launch:
    - executable: {cmd: "echo $(eval \"'$(exec-in-pkg homeokinetic gso_controller)'.endswith('/lib/gso_controller/homeokinetic')\")", name: e, output: screen}
- case: "exec-in-pkg of an executable the package lacks"
  launch: |
    launch:
    - executable: {cmd: "echo $(exec-in-pkg no_such_exe gso_controller)", name: e, output: screen}
- case: "set_use_sim_time true fails too"
  launch: |
    launch:
    - set_use_sim_time: {value: 'true'}
    - executable: {cmd: "echo never", name: e, output: screen}
- case: "param: the first set_parameter of that name, as text"
  launch: |
    launch:
    - set_parameter: {name: p, value: "5"}
    - set_parameter: {name: p, value: "6"}
    - set_parameter: {name: flag, value: "true"}
    - set_parameter: {name: word, value: "abc"}
    - executable: {cmd: "echo $(param p) $(param flag) $(param word) $(param none default)", name: e, output: screen}
- case: "emulate_tty: the process writes to terminals"
  launch: |
    launch:
    - executable: {cmd: "python3 -c \"import sys; print(sys.stdout.isatty(), sys.stderr.isatty()); print(2, file=sys.stderr)\"", name: t, output: screen, emulate_tty: true}
    - executable: {cmd: "python3 -c \"import sys; print(sys.stdout.isatty())\"", name: n, output: both}
- case: "xml: emulate_tty"
  xml: |
    <launch>
      <executable cmd="python3 -c &quot;import sys; print(sys.stdout.isatty())&quot;" name="x" output="both" emulate_tty="true"/>
    </launch>
- case: "after a reset a configuration it did not keep is gone"
  launch: |
    launch:
    - arg: {name: x, default: 'one'}
    - reset: {keep: [{name: y, value: 'k'}]}
    - executable: {cmd: "echo $(var y no-y) $(var x no-x)", name: e, output: screen}
- case: "an empty reset fails in launch_yaml"
  launch: |
    launch:
    - reset:
    - executable: {cmd: "echo never", name: e, output: screen}
