# Read by the node case "a params file with allow_substs" (node_cases.yaml): the launcher
# substitutes the launch configuration x inside this file (comments too) before the node
# gets it.
/**:
  ros__parameters:
    from_var: $(var x)
    text: "x is $(var x)"
