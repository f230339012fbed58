# Launch files run by both the upstream `ros2 launch` (record_launch.py writes what the node
# got into node_cases.json) and ours (tests/test_launch_fallback.py). REPORT is replaced by
# the path of report_node.py. Each case is one YAML launch file.
- case: param types, untyped and typed
  launch: |
    launch:
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: int_plain, value: 100}
        - {name: int_quoted, value: '100'}
        - {name: int_as_str, value: '100', type: str}
        - {name: bool_as_str, value: 'true', type: str}
        - {name: float_quoted, value: "0.01"}
        - {name: float_plain, value: 0.01}
        - {name: bool_plain, value: true}
        - {name: text, value: hello}
        - {name: list_plain, value: [1, 2, 3]}
        - {name: list_quoted, value: '[1, 2, 3]'}
        - {name: list_str, value: [a, b]}
        - {name: list_of_str, value: [a, b], type: list_of_str}
        - {name: list_of_int, value: [1, 2], type: list_of_int}
        - {name: int_typed, value: 5, type: int}
        - {name: float_typed, value: 5.5, type: float}
        - {name: bool_typed, value: true, type: bool}
        - {name: list_bool, value: [true, false]}
        - {name: colon_text, value: 'a: 1'}
        - {name: empty_quoted, value: ''}
        - {name: as_yaml, value: '[1, 2]', type: yaml}
        - {name: yaml_int, value: '7', type: yaml}
- case: param values from substitutions
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - arg: {name: word, default: 'abc'}
    - arg: {name: lst, default: '[1, 2]'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: from_var, value: $(var n)}
        - {name: from_var_str, value: $(var n), type: str}
        - {name: word, value: $(var word)}
        - {name: lst, value: $(var lst)}
        - {name: mixed, value: 'x$(var n)'}
        - {name: spaced, value: '$(var n)  '}
        - {name: to_int, value: $(var n), type: int}
        - {name: to_float, value: $(var n), type: float}
        - {name: to_yaml, value: $(var n), type: yaml}
        - {name: in_list, value: [$(var n), 2]}
        - {name: in_str_list, value: [a, $(var n)], type: list_of_str}
        - name: group
          param:
          - {name: inner, value: 2}
- case: args split as a shell splits them
  launch: |
    launch:
    - node:
        exec: REPORT
        output: screen
        args: "--greeting 'hello world' --n 2"
- case: ros_args split as a shell splits them
  launch: |
    launch:
    - node:
        exec: REPORT
        output: screen
        ros_args: "-p 'greeting:=hello world' -r chatter:=talk"
- case: name, namespace, remap
  launch: |
    launch:
    - node:
        exec: REPORT
        output: screen
        name: renamed
        namespace: space
        remap:
        - {from: chatter, to: other}
- case: absolute namespace inside a pushed namespace
  launch: |
    launch:
    - group:
        - push_ros_namespace: {namespace: outer}
        - node: {exec: REPORT, output: screen, namespace: /abs}
- case: relative namespace inside a pushed namespace
  launch: |
    launch:
    - group:
        - push_ros_namespace: {namespace: outer}
        - node: {exec: REPORT, output: screen, namespace: inner}
- case: nested pushed namespaces
  launch: |
    launch:
    - group:
        - push_ros_namespace: {namespace: a}
        - group:
            - push_ros_namespace: {namespace: b}
            - node: {exec: REPORT, output: screen}
- case: a pushed absolute namespace
  launch: |
    launch:
    - group:
        - push_ros_namespace: {namespace: a}
        - push_ros_namespace: {namespace: /b}
        - node: {exec: REPORT, output: screen}
- case: "refused: {name: p, value: [1, 2], type: list_of_str}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: [1, 2], type: list_of_str}
- case: "refused: {name: p, value: '1', type: number}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: '1', type: number}
- case: "refused: {name: p, value: '[1, 2]', type: list_of_int}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: '[1, 2]', type: list_of_int}
- case: "refused: {name: p, value: '5', type: int}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: '5', type: int}
- case: "refused: {name: p, value: 5, type: float}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: 5, type: float}
- case: "refused: {name: p, value: 5, type: str}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: 5, type: str}
- case: "refused: {name: p, value: [1, 2], type: list_of_float}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: [1, 2], type: list_of_float}
- case: "refused: {name: p, value: [1, 2.5]}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: [1, 2.5]}
- case: "refused: {name: p, value: [a, 1]}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: [a, 1]}
- case: "refused: {name: p, value: ['$(var n)', '4']}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: ['$(var n)', '4']}
- case: "refused: {name: p, value: $(var n), type: bool}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: $(var n), type: bool}
- case: "refused: {name: p, value: $(var n), type: list_of_int}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: $(var n), type: list_of_int}
- case: "refused: {name: p, value: '$(var n): 1'}"
  launch: |
    launch:
    - arg: {name: n, default: '3'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: p, value: '$(var n): 1'}
- case: "xml: param values and types"
  xml: |
    <launch>
      <arg name="n" default="3"/>
      <node exec="REPORT" output="screen" name="x_node" namespace="ns" args="--a 'b c'">
        <param name="int_text" value="100"/>
        <param name="float_text" value="0.01"/>
        <param name="bool_text" value="true"/>
        <param name="word" value="hello"/>
        <param name="as_str" value="100" type="str"/>
        <param name="from_var" value="$(var n)"/>
        <param name="from_var_str" value="$(var n)" type="str"/>
        <param name="listed" value="2, 5, 8" value-sep=", "/>
        <param name="listed_f" value="2., 5., 8." value-sep=", "/>
        <param name="listed_s" value="'2', '5', '8'" value-sep=", "/>
        <param name="listed_str" value="2, 5, 8" value-sep=", " type="list_of_str"/>
        <param name="yaml_list" value="[1, 2]"/>
        <param name="empty" value="''"/>
        <param name="group">
          <param name="inner" value="2"/>
        </param>
        <remap from="chatter" to="talk"/>
      </node>
    </launch>
- case: "xml: groups, namespaces, let, include-free"
  xml: |
    <launch>
      <let name="who" value="world"/>
      <group>
        <push-ros-namespace namespace="outer"/>
        <node exec="REPORT" output="screen">
          <param name="greeting" value="hello-$(var who)"/>
        </node>
      </group>
    </launch>
- case: "xml: an unknown attribute"
  xml: |
    <launch>
      <node exec="REPORT" output="screen" respawn_me="true"/>
    </launch>
- case: "xml: a param type int on text"
  xml: |
    <launch>
      <node exec="REPORT" output="screen">
        <param name="p" value="5" type="int"/>
        <param name="q" value="5" type="float"/>
      </node>
    </launch>
- case: "set_parameter and set_remap in a scoped group"
  launch: |
    launch:
    - group:
        - push_ros_namespace: {namespace: ns1}
        - set_remap: {from: chatter, to: talk}
        - set_parameter: {name: p, value: "3"}
        - node: {exec: REPORT, name: h, output: screen}
- case: "set_parameter and set_remap are not forwarded into a group that does not forward"
  launch: |
    launch:
    - set_parameter: {name: top, value: "a"}
    - set_remap: {from: chatter, to: top_chat}
    - group:
        scoped: true
        forwarding: false
        children:
        - node: {exec: REPORT, name: h, output: screen}
- case: "set_remap before a node's own remap of the same name"
  launch: |
    launch:
    - set_remap: {from: chatter, to: first}
    - node: {exec: REPORT, name: h, output: screen, remap: [{from: chatter, to: own}]}
- case: "a node's own parameter over set_parameter's"
  launch: |
    launch:
    - set_parameter: {name: p, value: "1"}
    - set_parameter: {name: q, value: "'12'"}
    - node: {exec: REPORT, name: h, output: screen, param: [{name: p, value: 5}]}
- case: "set_parameter with a substitution"
  launch: |
    launch:
    - arg: {name: x, default: "2.5"}
    - set_parameter: {name: p, value: "$(var x)"}
    - set_parameter: {name: flag, value: "true"}
    - node: {exec: REPORT, name: h, output: screen}
- case: "set_parameter value a YAML number"
  launch: |
    launch:
    - set_parameter: {name: p, value: 3}
    - node: {exec: REPORT, name: h, output: screen}
- case: "after a group: set_parameter in a scoped group stays there"
  launch: |
    launch:
    - group:
        - set_parameter: {name: p, value: "1"}
    - node: {exec: REPORT, name: h, output: screen}
- case: "xml: set_parameter and set_remap"
  xml: |
    <launch>
      <set_parameter name="p" value="7"/>
      <set_remap from="chatter" to="xml_chat"/>
      <node exec="REPORT" name="h" output="screen"/>
    </launch>
- case: "numbers in exponent form, from the file and from arguments"
  args: ["t:=5e-2", "big:=2e6"]
  launch: |
    launch:
    - arg: {name: t, default: '1e-3'}
    - arg: {name: big, default: '0'}
    - node:
        exec: REPORT
        output: screen
        param:
        - {name: from_arg, value: $(var t)}
        - {name: big, value: $(var big)}
        - {name: plain_exp, value: 1e-3}
        - {name: quoted_exp, value: '1e3'}
        - {name: exp_list, value: '[1e-3, 2e-3]'}
        - {name: inf_text, value: '.inf'}
- case: "xml: numbers in exponent form"
  xml: |
    <launch>
      <node exec="REPORT" output="screen">
        <param name="a" value="1e3"/>
        <param name="b" value="1e-3"/>
        <param name="c" value="inf"/>
      </node>
    </launch>
- case: "a params file with allow_substs"
  launch: |
    launch:
    - arg: {name: x, default: '42'}
    - node:
        exec: REPORT
        name: h
        output: screen
        param:
        - {from: PARAMS_FILE, allow_substs: true}
- case: "a group that does not forward drops the pushed namespace"
  launch: |
    launch:
    - push-ros-namespace: {namespace: outer_ns}
    - group:
        scoped: true
        forwarding: false
        children:
        - node: {exec: REPORT, name: h, output: screen}
- case: "ros_args before name, namespace and remap: theirs win"
  launch: |
    launch:
    - node:
        exec: REPORT
        name: given
        namespace: given_ns
        output: screen
        remap: [{from: chatter, to: by_remap}]
        ros_args: "-r __node:=by_ros_args -r __ns:=/by_ros_args_ns -r chatter:=by_ros_args_chat"
- case: "reset clears the launch configurations, namespace and set_parameter, then keeps"
  launch: |
    launch:
    - arg: {name: x, default: 'one'}
    - push-ros-namespace: {namespace: ns}
    - set_parameter: {name: g, value: "1"}
    - set_remap: {from: chatter, to: remapped}
    - reset:
        keep: [{name: y, value: "$(var x)-kept"}]
    - node: {exec: REPORT, name: h, output: screen, args: "$(var y)"}
- case: "xml: reset with keep"
  xml: |
    <launch>
      <let name="x" value="one"/>
      <reset><keep name="y" value="$(var x)-kept"/></reset>
      <node exec="REPORT" name="h" output="screen" args="$(var y)"/>
    </launch>
