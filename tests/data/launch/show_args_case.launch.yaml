launch:
- arg: {name: mode, default: fast, description: "how fast", choice: [{value: fast}, {value: slow}]}
- arg: {name: need}
- arg: {name: flag, default: "false"}
- group:
    if: $(var flag)
    children:
    - arg: {name: inner, default: "x", description: "declared in an if group"}
- group:
    children:
    - arg: {name: grouped, default: "y"}
