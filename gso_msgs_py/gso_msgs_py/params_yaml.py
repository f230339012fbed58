"""A ROS params file read as rcl reads it, for the project's readers of a file a node
will be given (the nodes' start-up check, the runner's scenarios): rcl's YAML parser
refuses anchors and aliases (`&a` / `*a`, an RCLError traceback in the node) and the
stack's readers recurse, so a file nested deeper than MAX_DEPTH is refused with one line
before any of them reads it (5000 levels were a RecursionError). No ROS import."""

from __future__ import annotations

import yaml

MAX_DEPTH = 64  # mappings / lists inside one another; a params file needs a handful


class ParamsFileError(ValueError):
    """Why the text cannot be a ROS params file, in one line."""


def load_params_text(text: str):
    """The YAML document of text (safe_load), after refusing what rcl cannot read."""
    depth = 0
    try:
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
                mark = event.start_mark
                raise ParamsFileError(
                    f"line {mark.line + 1}: YAML anchors and aliases (&name, *name) are not "
                    "read by ROS (rcl's parser refuses them): write the values out")
            if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
                depth += 1
                if depth > MAX_DEPTH:
                    raise ParamsFileError(f"line {event.start_mark.line + 1}: nested more "
                                          f"than {MAX_DEPTH} levels deep")
            elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
                depth -= 1
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ParamsFileError(f"not valid YAML ({' '.join(str(exc).split())[:200]})") \
            from None
